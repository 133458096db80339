// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/calibration_session.hpp"

#include "relia/core/clock.hpp"
#include "relia/core/log.hpp"
#include "relia/relia_client.h"

#include <cmath>
#include <cstdio>

namespace relia::daemon {
namespace {

std::string measuring_for(double seconds)
{
    char text[40];
    std::snprintf(text, sizeof text, ": measuring for %.1f s", seconds);
    return text;
}

}  // namespace

void CalibrationSession::start(std::optional<float> height, Service& service)
{
    height_ = height;
    standing_.clear();
    pivot_.clear();
    const double rate = service.config().frame_rate;
    standing_.reserve(static_cast<std::size_t>(std::ceil(model::kCalibrationSeconds * rate)) + 1);
    pivot_.reserve(static_cast<std::size_t>(std::ceil(model::kPivotSeconds * rate)) + 1);
    std::array<TrackerSample, kTrackerRoleCount> stale;
    service.take_step_samples(stale);  // steps from before the request are not the stance
    begin(Phase::Standing, model::kCalibrationSeconds, "stand straight, arms down at your sides, look ahead", service);
}

void CalibrationSession::begin(Phase phase, double seconds, const std::string& what, Service& service)
{
    phase_ = phase;
    ends_ns_ = monotonic_now_ns() + static_cast<std::int64_t>(seconds * 1e9);
    const std::string message = what + measuring_for(seconds);
    service.publisher().set_calibration_status(RELIA_CALIBRATION_CAPTURING, message);
    log_info("calibration: " + message);
}

model::CalibrationRequest CalibrationSession::request(const Service& service) const
{
    return {height_, service.config().floor_height};
}

std::optional<Result<model::Calibration>> CalibrationSession::collect(Service& service)
{
    if (!capturing()) return std::nullopt;
    std::array<TrackerSample, kTrackerRoleCount> step;
    if (service.take_step_samples(step)) (phase_ == Phase::Standing ? standing_ : pivot_).push_back(step);
    if (monotonic_now_ns() < ends_ns_) return std::nullopt;
    const model::InputCalibration configured = service.config().input_calibration(false);
    if (phase_ == Phase::Standing) {
        // A standing capture it cannot trust is refused now, not after the second pose.
        Result<model::Calibration> standing = model::calibrate(standing_, configured, request(service));
        if (!standing) {
            phase_ = Phase::Idle;
            return standing;
        }
        std::string what = "now look left, right, up and down, and roll and bend both wrists";
        if (configured.configured_mask & role_bit(static_cast<int>(TrackerRole::Pelvis)))
            what += ", twist and tilt the hips";
        begin(Phase::SecondPose, model::kPivotSeconds, what + "; shoulders and forearms still", service);
        return std::nullopt;
    }
    phase_ = Phase::Idle;
    return model::calibrate(standing_, pivot_, configured, request(service));
}

}  // namespace relia::daemon
