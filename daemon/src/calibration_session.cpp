// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/calibration_session.hpp"

#include "relia/core/clock.hpp"
#include "relia/core/log.hpp"
#include "relia/relia_client.h"

#include <cmath>

namespace relia::daemon {

void CalibrationSession::start(std::optional<float> height, Service& service)
{
    capturing_ = true;
    height_ = height;
    steps_.clear();
    steps_.reserve(static_cast<std::size_t>(std::ceil(model::kCalibrationSeconds * service.config().frame_rate)) + 1);
    std::array<TrackerSample, kTrackerRoleCount> stale;
    service.take_step_samples(stale);  // steps from before the request are not the stance
    ends_ns_ = monotonic_now_ns() + static_cast<std::int64_t>(model::kCalibrationSeconds * 1e9);
    const std::string what = "stand straight, arms down at your sides, look ahead: measuring for 3 s";
    service.publisher().set_calibration_status(RELIA_CALIBRATION_CAPTURING, what);
    log_info("calibration: " + what);
}

std::optional<Result<model::Calibration>> CalibrationSession::collect(Service& service)
{
    if (!capturing_) return std::nullopt;
    std::array<TrackerSample, kTrackerRoleCount> step;
    if (service.take_step_samples(step)) steps_.push_back(step);
    if (monotonic_now_ns() < ends_ns_) return std::nullopt;
    capturing_ = false;
    const DaemonConfig& config = service.config();
    return model::calibrate(steps_, config.input_calibration(false), {height_, config.floor_height});
}

}  // namespace relia::daemon
