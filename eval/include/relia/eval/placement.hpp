// SPDX-License-Identifier: Apache-2.0
// How the trackers sit on the user, for the evaluation's miscalibration
// scenario (docs/evaluation.md, "Miscalibrated trackers"): each recording's
// trackers worn with a fixed offset drawn from realistic bounds and the
// height configured wrong, evaluated as they are, and after the calibration
// (model/calibration.hpp) run on the same user standing still for 3 s and
// then in the second pose first.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/core/tracker_frame.hpp"
#include "relia/eval/evaluation.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace relia::eval {

// What a user got wrong: each tracker worn with `mounts[r]` (the tracker's
// joint = device x mount; the configuration still says the identity) and
// the height configured as `height_factor` times theirs.
struct Miscalibration {
    std::array<RigidPose, kTrackerRoleCount> mounts{};
    float height_factor = 1.0f;
};

// Per role: 1-5 cm in a random direction and 10-20 degrees about a random
// axis; the height 10 % too low to 10 % too high.
Miscalibration draw_miscalibration(std::uint64_t seed);

// The device's pose for a joint worn with `mount`: joint = device x mount.
RigidPose worn(const RigidPose& joint, const RigidPose& mount);

// A mean-shape user standing still for model::kCalibrationSeconds at 60 Hz
// as the calibration asks, facing `yaw`, on the floor at 0, wearing `mounts`:
// the pelvis tracker too; standing as the training set's subjects stand (model::standing_joints),
// each joint off that by a person's own way of standing (7 degrees for the
// head, 13 for the wrists), with 1 cm of sway and the trackers' noise.
std::vector<std::array<TrackerSample, kTrackerRoleCount>> standing_capture(
    float yaw, const std::array<RigidPose, kTrackerRoleCount>& mounts, std::uint64_t seed);
// The same user in the second pose for model::kPivotSeconds: looking
// around and nodding (part of the nod in the neck, so the head joint moves
// a little), rolling and bending the wrists with the forearms still, and
// twisting and tilting the hips, each with its own amplitude and period.
std::vector<std::array<TrackerSample, kTrackerRoleCount>> pivot_capture(
    float yaw, const std::array<RigidPose, kTrackerRoleCount>& mounts, std::uint64_t seed);

// How the training set's subjects stand with the arms down (still frames,
// wrists at the hips): each role's mean joint relative to
// model::arms_down_frames, and its spread (mean angle from that mean).
struct StandingStance {
    std::array<Eigen::Quaternionf, 3> mean{};
    std::array<double, 3> spread_deg{};
    long frames = 0;
};
StandingStance measure_standing_stance(const std::vector<TestRecording>& recordings);

// How much of a head's turn left and right, and of its nod, the subjects
// make in the neck rather than at the head joint: per recording, the slope
// of the neck's rotation from the chest over the head's; its 10th, 50th and
// 90th percentiles over the recordings.
struct NeckShares {
    struct Spread {
        double p10 = 0, median = 0, p90 = 0;
    };
    Spread turn, nod;
    long recordings = 0;
};
NeckShares measure_neck_shares(const std::vector<TestRecording>& recordings);

}  // namespace relia::eval
