// SPDX-License-Identifier: Apache-2.0
// A calibration started by RELIA_CALIBRATE_SIGNAL (`relia calibrate`): the
// loop's step samples over model::kCalibrationSeconds, calibrated against the
// running configuration without its calibration. Runs on the supervisor's
// thread, never the loop's: the loop only hands over its samples.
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
    bool capturing() const { return capturing_; }
    // Takes the newest step's samples; once the capture has lasted its time, its outcome.
    std::optional<Result<model::Calibration>> collect(Service& service);

private:
    bool capturing_ = false;
    std::optional<float> height_;
    std::int64_t ends_ns_ = 0;
    std::vector<std::array<TrackerSample, kTrackerRoleCount>> steps_;
};

}  // namespace relia::daemon
