// SPDX-License-Identifier: Apache-2.0
// [outputs.vmc]: the body over the VMC protocol, performer side, as VTuber
// tools (VSeeFace, VMagicMirror, Warudo...) receive it: every bone's local
// rotation in Unity's frame, the hips carrying the world pose.
#pragma once

#include "relia/core/result.hpp"
#include "relia/outputs/osc_sender.hpp"

#include <memory>

namespace relia::outputs {

struct VmcConfig {
    OscTarget target{"127.0.0.1", 39539, 1};  // VMC's usual port
};

class VmcOutput final : public OscOutput {
public:
    // Resolves the address; `height` scales the bone offsets sent.
    static Result<std::unique_ptr<VmcOutput>> open(const VmcConfig& config, float height);
    std::string_view name() const override { return "vmc"; }

private:
    using OscOutput::OscOutput;
};

}  // namespace relia::outputs
