// SPDX-License-Identifier: Apache-2.0
// Training-data augmentation, drawn per sequence: left-right
// mirroring, playback speed, body size, heading and room placement, and the
// tracker-to-joint calibration error real devices have. Each is switched on
// by name (`relia train --augment mirror,speed,...`), so an ablation can
// train with any subset.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"

#include <array>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace relia::train {

// The joint on the other side of the body (a joint on the midline is its own).
inline constexpr std::array<int, kJointCount> kMirrorJoint = {0,  2,  1,  3,  5,  4,  6,  8,  7,  9,  11,
                                                              10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20};

// A rotation seen in the mirror x -> -x (SMPL's +x is the subject's left):
// M R M with M = diag(-1, 1, 1), which for a quaternion negates y and z.
Eigen::Quaternionf mirror_rotation(const Eigen::Quaternionf& rotation);
// The pose reflected across the world's x = 0 plane, left and right joints
// swapped: the same motion done by the other side of the body.
LocalPose mirror_pose(const LocalPose& pose);

// `frames` played at `speed` times the original speed, resampled at the same
// frame rate (rotations by slerp, the root linearly): frame k of the result
// is the source at time k * speed frames. Frames needed for `count` output
// frames: source_frames_for(count, speed).
int source_frames_for(int count, double speed);
void change_speed(std::span<const LocalPose> frames, double speed, std::span<LocalPose> out);

struct Augmentation {
    bool mirror = false;       // half the sequences mirrored
    bool speed = false;        // each sequence at a speed drawn from [kMinSpeed, kMaxSpeed]
    bool height = false;       // each sequence's body scaled to a height in [kMinHeight, kMaxHeight]
    bool placement = false;    // each sequence turned to a random heading and moved in the room
    bool calibration = false;  // each tracker of a sequence off its joint by a constant rotation and offset

    static constexpr double kMinSpeed = 0.7, kMaxSpeed = 1.4;
    static constexpr double kMinHeight = 1.5, kMaxHeight = 2.0;  // metres, standing
    static constexpr double kRoomHalfWidth = 3.0;                // metres around the origin
    static constexpr double kCalibrationDegrees = 15.0;          // at most, about a random axis
    static constexpr double kCalibrationMetres = 0.04;           // at most, in the joint's frame

    static constexpr std::string_view kNames = "mirror, speed, height, placement, calibration";
    // "none", "all" or a comma-separated list of the names above.
    static Result<Augmentation> parse(std::string_view list);
    std::string to_string() const;
    double max_speed() const { return speed ? kMaxSpeed : 1.0; }
};

// What one sequence got.
struct SequenceAugmentation {
    bool mirrored = false;
    double speed = 1.0;
    float scale = 1.0f;  // body size against the mean shape
    float yaw = 0.0f;    // radians about +y, then
    Eigen::Vector3f offset = Eigen::Vector3f::Zero();
    std::array<RigidPose, kTrackerRoleCount> calibration{};  // tracker = joint x calibration

    static SequenceAugmentation draw(const Augmentation& augmentation, std::mt19937_64& rng);
    // The local pose after mirroring and placement (speed is applied before).
    LocalPose apply(const LocalPose& pose) const;
    // A tracker's reading of its joint.
    RigidPose tracker(int role, const RigidPose& joint) const;
};

}  // namespace relia::train
