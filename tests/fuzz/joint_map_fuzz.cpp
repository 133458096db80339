// SPDX-License-Identifier: Apache-2.0
// Fuzz target: joint maps. An accepted map maps the pelvis, and every entry
// has a rotation for axes and a finite twist.
#include "fuzz_check.hpp"

#include "relia/data/retarget.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const Result<data::JointMap> map = data::parse_joint_map(text, "fuzz.map");
    if (fuzz::refused(map, "fuzz.map")) return 0;
    fuzz::check(map->joints[0].has_value());
    for (const auto& entry : map->joints) {
        if (!entry) continue;
        fuzz::check(std::abs(entry->axes.determinant() - 1.0) < 1e-9);
        fuzz::check(std::isfinite(entry->twist_deg));
        fuzz::check(!entry->source.empty());
    }
    return 0;
}
