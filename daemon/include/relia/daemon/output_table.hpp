// SPDX-License-Identifier: Apache-2.0
// The one table of outputs: each row is a protocol's [outputs.<name>] table,
// how to read it and how to open it. Adding an output is its class in
// outputs/, its settings in OutputSettings and its row in output_table.cpp
// (docs/extending.md, "An output").
#pragma once

#include "relia/core/result.hpp"
#include "relia/drivers/runtime_devices.hpp"
#include "relia/outputs/frame_output.hpp"
#include "relia/outputs/solarxr_server.hpp"
#include "relia/outputs/vmc_output.hpp"
#include "relia/outputs/vrchat_output.hpp"

#include <memory>
#include <string_view>
#include <variant>
#include <vector>

namespace relia::daemon {

using OutputSettings = std::variant<outputs::VmcConfig, outputs::VrchatConfig, outputs::SolarxrConfig>;

// What opening an output may need beyond its own settings.
struct OutputContext {
    float height = Skeleton::kMeanShapeHeight;  // the user's, metres
    // Where the SolarXR server feeds the runtime's headset and controllers.
    std::shared_ptr<drivers::RuntimeDevices> runtime;
};

class TableReader;

// Reads [outputs]: every row's table, in table order; the enabled ones are
// appended to `out`. Unknown tables are errors.
Status read_outputs(TableReader& outputs_table, std::vector<OutputSettings>& out);

Result<std::shared_ptr<outputs::FrameOutput>> open_output(const OutputSettings& settings, const OutputContext& context);

// The names of the rows ("vmc, vrchat, solarxr"), for messages and docs.
std::string output_names();

}  // namespace relia::daemon
