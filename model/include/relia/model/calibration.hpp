// SPDX-License-Identifier: Apache-2.0
// The calibration a user does in seconds (docs/daemon.md, "Calibration"):
// stand straight, arms down at the sides, look ahead, for 3 s. From the
// trackers' joints over those seconds (each role's configured offset applied)
// it measures the user's height (or, when the height is given, the floor's),
// which way the body faces (from the hands: SMPL's +x is the subject's left),
// and the turn from each tracker's joint to the joint it is in that stance:
// the head upright and level, facing ahead; the wrists hanging, palms in,
// thumbs forward. So a headset read half a turn wrong, a controller held
// askew or a wrong height are put right for any source: runtime, hardware or
// a replay. A capture it cannot trust (a moving user, a lost tracker, an
// implausible height, hands not at the sides) is refused with the reason.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"
#include "relia/core/tracker_frame.hpp"
#include "relia/model/tracker_input.hpp"

#include <array>
#include <optional>
#include <span>
#include <string>

namespace relia::model {

// How long the user stands still.
inline constexpr double kCalibrationSeconds = 3.0;

// The joints (world orientations) of each role for a body facing `yaw`
// (radians about +y, 0: SMPL's +z): SMPL's upright head and its T-pose arms
// turned down about the body's forward axis, palms in, thumbs forward...
std::array<Eigen::Quaternionf, kTrackerRoleCount> arms_down_frames(float yaw);
// The heading (yaw, as above) of a body whose wrists are at `left` and
// `right`: SMPL's +x is the subject's left, so forward is left-right x up.
float heading_from_hands(const Eigen::Vector3f& left, const Eigen::Vector3f& right);
// ...and as people stand when asked to (the training set's subjects; see
// calibration.cpp): what the calibration turns each tracker's joint onto.
std::array<Eigen::Quaternionf, kTrackerRoleCount> standing_joints(float yaw);

struct Calibration {
    float height = Skeleton::kMeanShapeHeight;  // metres
    float floor_height = 0.0f;                  // metres, in the sources' frame
    // joint = configured joint x turn, per role; the identity where not measured.
    std::array<Eigen::Quaternionf, kTrackerRoleCount> turns{
        Eigen::Quaternionf::Identity(), Eigen::Quaternionf::Identity(), Eigen::Quaternionf::Identity(),
        Eigen::Quaternionf::Identity()};
    std::uint8_t measured_mask = 0;  // roles whose turn it measured

    // The input stage with it: each role's offset turned, the height set.
    void apply_to(InputCalibration& input) const;
    // "height 1.74 m, floor 0.00 m; head turned 180 deg, ..." for people.
    std::string describe() const;
};

struct CalibrationRequest {
    // Known: the floor is measured from it. Otherwise the height is, over `floor_height`.
    std::optional<float> height;
    float floor_height = 0.0f;
};

// `samples`: each step's tracker samples over the capture (world frame, as
// the drivers deliver them); `configured`: the input stage without any
// calibration (offsets, roles, height), which places them.
Result<Calibration> calibrate(std::span<const std::array<TrackerSample, kTrackerRoleCount>> samples,
                              const InputCalibration& configured, const CalibrationRequest& request);

}  // namespace relia::model
