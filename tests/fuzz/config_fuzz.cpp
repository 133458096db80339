// SPDX-License-Identifier: Apache-2.0
// Fuzz target: reliad's TOML configuration. Whatever the text, an error names
// the file, and an accepted configuration keeps every documented bound.
#include "fuzz_check.hpp"

#include "relia/daemon/config.hpp"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const Result<daemon::DaemonConfig> config = daemon::parse_config(text, "fuzz.toml");
    if (fuzz::refused(config, "fuzz.toml")) return 0;
    fuzz::check(config->frame_rate >= 1.0 && config->frame_rate <= 1000.0);
    fuzz::check(config->output_rate == 0.0 || (config->output_rate >= 1.0 && config->output_rate <= 1000.0));
    fuzz::check(config->published_rate() >= 1.0 && config->published_rate() <= 1000.0);
    fuzz::check(config->weight_precision == model::WeightPrecision::Float32 ||
                config->weight_precision == model::WeightPrecision::Float16);
    fuzz::check(std::isfinite(config->height) && config->height > 0.0f);
    fuzz::check((config->output.mode & 0022) == 0 && (config->output.mode & 0200) != 0);
    fuzz::check(!config->output.name.empty() && config->output.name != "." && config->output.name != "..");
    fuzz::check(config->output.name.find('/') == std::string::npos);
    fuzz::check(config->output.slots > 0);
    for (const auto& role : config->roles) {
        if (!role) continue;
        fuzz::check(role->source >= 0 && static_cast<std::size_t>(role->source) < config->sources.size());
        fuzz::check(role->offset.position.allFinite() && role->offset.orientation.coeffs().allFinite());
    }
    return 0;
}
