// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the user's calibration file (daemon/calibration_file.hpp).
// Whatever the text, an error names the file, and an accepted calibration has
// a height and floor within the configuration's bounds, unit turns and offsets
// within 0.3 m.
#include "fuzz_check.hpp"

#include "relia/daemon/calibration_file.hpp"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const Result<model::Calibration> calibration = daemon::parse_calibration(text, "calibration.toml");
    if (fuzz::refused(calibration, "calibration.toml")) return 0;
    fuzz::check(std::isfinite(calibration->height) && calibration->height >= 0.5f && calibration->height <= 2.5f);
    fuzz::check(std::isfinite(calibration->floor_height) && std::abs(calibration->floor_height) <= 10.0f);
    for (const Eigen::Quaternionf& turn : calibration->turns)
        fuzz::check(turn.coeffs().allFinite() && std::abs(turn.norm() - 1.0f) < 1e-4f);
    for (const Eigen::Vector3f& offset : calibration->offsets)
        fuzz::check(offset.allFinite() && offset.norm() <= model::kMaxPivotOffsetM);
    return 0;
}
