// SPDX-License-Identifier: Apache-2.0
// Synthetic BVH motion with a known SMPL pose behind it, for retargeting tests.
// The source skeleton is the SMPL mean shape, each joint with its own axis
// frame (as a MotionBuilder-style rig has), so retargeting it back must
// recover the SMPL pose.
#pragma once

#include "relia/core/skeleton.hpp"

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace relia::testing {

struct SyntheticRig {
    // Source joint name per SMPL joint; empty = the source skeleton lacks it
    // (its pose must then keep the identity local rotation).
    std::array<std::string, kJointCount> names;
    // Columns: the source axes along the SMPL joint's +x, +y, +z.
    std::array<Eigen::Matrix3d, kJointCount> axes;
    // Rotation channel order per joint, e.g. "ZXY".
    std::array<std::string, kJointCount> rotation_order;
    double units_per_metre = 100.0;
    bool ground_root = false;  // a "joint_Root" node at the origin above the pelvis, as Bandai has
    // Where a joint sits from its source parent, in metres and SMPL body
    // directions, where the source body is not SMPL's (a leaning lumbar bone,
    // a zero-length link); the poses' rotations stay the truth.
    std::array<std::optional<Eigen::Vector3d>, kJointCount> bone_override;
    // Write the root's OFFSET as this (metres) and its position channels
    // relative to it, for readers that add channels to the offset.
    std::optional<Eigen::Vector3d> root_offset_added;

    // The Bandai Namco rig: its joint names and the built-in map's axes.
    static SyntheticRig bandai();
    // The rig a joint map describes (names, axes, units; centimetres for auto).
    static SyntheticRig from_map(std::string_view map_text);
    // Every SMPL joint, random axis permutations and channel orders, metres.
    static SyntheticRig random(std::mt19937& rng);

    std::string joint_map() const;  // the joint map text that describes this rig
    std::string bvh(const std::vector<LocalPose>& poses, double frame_time) const;
};

// Random poses: every joint the rig has turned by up to `max_angle` radians,
// the rest kept at identity, the pelvis wandering about (0, 0.95, 0).
std::vector<LocalPose> random_poses(const SyntheticRig& rig, int count, double max_angle, std::mt19937& rng);

// Poses a body makes: every joint the rig has turned a little (up to 0.2
// rad about a random axis), the elbows and knees bent 0-100 degrees about
// SMPL's hinge axes, the body upright.
std::vector<LocalPose> anatomical_poses(const SyntheticRig& rig, int count, std::mt19937& rng);

}  // namespace relia::testing
