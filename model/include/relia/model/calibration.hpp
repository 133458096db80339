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
//
// Where each tracker sits on its joint (a controller's handle against the
// wrist, a headset against the head joint) a standing capture cannot see.
// A second pose shows it: the user looks around (left, right, up, down) and
// rolls and bends both wrists, shoulders and forearms still, and twists the
// hips if a pelvis tracker is worn. Each joint then stays put while its
// tracker turns about it, so the tracker's offset from its joint solves
// p_i + R_i o = c by least squares over the samples (measure_pivot_offsets).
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
// How long the second pose is measured: looking around and rolling the wrists.
inline constexpr double kPivotSeconds = 2.5;
// The farthest a measured offset may move a joint from where the configuration puts it.
inline constexpr float kMaxPivotOffsetM = 0.3f;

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
    // Where each role's joint is in its configured joint's frame (metres), from
    // the second pose; zero where not measured.
    std::array<Eigen::Vector3f, kTrackerRoleCount> offsets{Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero(),
                                                           Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero()};
    std::uint8_t offset_mask = 0;  // roles whose offset it measured: the second pose was measured

    // The input stage with it: each role's offset moved and turned, the height set.
    void apply_to(InputCalibration& input) const;
    // "height 1.74 m, floor 0.00 m; head turned 180 deg, ..." for people.
    std::string describe() const;
};

struct CalibrationRequest {
    // Known: the floor is measured from it. Otherwise the height is, over `floor_height`.
    std::optional<float> height;
    float floor_height = 0.0f;
};

using CalibrationCapture = std::span<const std::array<TrackerSample, kTrackerRoleCount>>;

struct PivotOffsets {
    std::array<Eigen::Vector3f, kTrackerRoleCount> offsets{Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero(),
                                                           Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero()};
    std::uint8_t measured_mask = 0;
};

// The body the second pose is measured on, from the standing capture.
struct PivotBody {
    float heading = 0.0f;                       // radians about +y from SMPL's +z (heading_from_hands)
    float height = Skeleton::kMeanShapeHeight;  // metres
};

// The second pose: each configured role's joint in its configured joint's
// frame, from `samples` over the capture. A head turns partly in the neck
// (as the training set's subjects do), so its pivot is moved up the neck of
// `body` to the head joint. Refused, with what to do, when a tracker was
// lost, turned too little about two axes, or its joint moved.
Result<PivotOffsets> measure_pivot_offsets(CalibrationCapture samples, const InputCalibration& configured,
                                           const PivotBody& body);

// `standing`: each step's tracker samples over the standing capture (world
// frame, as the drivers deliver them); `pivot`: the second pose's, or empty
// to keep the configured offsets; `configured`: the input stage without any
// calibration (offsets, roles, height), which places them.
Result<Calibration> calibrate(CalibrationCapture standing, CalibrationCapture pivot, const InputCalibration& configured,
                              const CalibrationRequest& request);
// The standing capture alone.
inline Result<Calibration> calibrate(CalibrationCapture standing, const InputCalibration& configured,
                                     const CalibrationRequest& request)
{
    return calibrate(standing, {}, configured, request);
}

}  // namespace relia::model
