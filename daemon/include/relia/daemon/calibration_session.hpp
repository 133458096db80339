// SPDX-License-Identifier: Apache-2.0
// A calibration started by RELIA_CALIBRATE_SIGNAL (`relia calibrate`): the
// loop's step samples over model::kCalibrationSeconds standing still, then
// over model::kPivotSeconds in the second pose (model/calibration.hpp),
// calibrated against the running configuration without its calibration. A
// standing capture it refuses ends the session at once. Runs on the
// supervisor's thread, never the loop's: the loop only hands over its samples.
#pragma once

#include "relia/daemon/service.hpp"
#include "relia/model/calibration.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace relia::daemon {

class CalibrationSession {
public:
    // Starts a capture (one under way starts over); `height` known, or measured.
    void start(std::optional<float> height, Service& service);
    bool capturing() const { return phase_ != Phase::Idle; }
    // Takes the newest step's samples; once both poses have lasted their time
    // (or the standing one is refused), the outcome.
    std::optional<Result<model::Calibration>> collect(Service& service);

private:
    enum class Phase { Idle, Standing, SecondPose };
    using Steps = std::vector<std::array<TrackerSample, kTrackerRoleCount>>;

    // Starts capturing `phase` for `seconds`, telling the user `what`.
    void begin(Phase phase, double seconds, const std::string& what, Service& service);
    model::CalibrationRequest request(const Service& service) const;

    Phase phase_ = Phase::Idle;
    std::optional<float> height_;
    std::int64_t ends_ns_ = 0;
    Steps standing_, pivot_;
};

}  // namespace relia::daemon
