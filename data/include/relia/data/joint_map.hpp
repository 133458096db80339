// SPDX-License-Identifier: Apache-2.0
// Joint maps: which source (BVH) joint drives each SMPL-22 joint, and how the
// source joint's axes sit relative to the SMPL joint's. docs/joint-maps.md
// is the guide; in short, one SMPL joint a line:
//
//     # smpl-joint  source-joint  [X-AXIS Y-AXIS Z-AXIS] [twist DEG] [rotate RX RY RZ] [exact] [by-spine]
//     units cm                    # m, cm, mm, in, asf, a number of metres, or auto (the default)
//     root-offset auto            # add, replace or auto (the default): see BvhMotion
//     pelvis        Hips          -Y X Z
//     left_wrist    Hand_L        X Y Z twist -45
//     right_wrist   Hand_R        X -Y -Z rotate 0 0 23
//
// The axes say which source axes point along the SMPL joint's +x, +y and +z
// when the body stands with arms hanging (+x left, +y up, +z forward for the
// trunk and legs; arms hanging turns the arm frames by 90 degrees about z);
// they default to X Y Z (a source whose zero pose is a T-pose facing +z with
// world-aligned frames). `twist` turns the SMPL frame about its bone,
// `rotate` by any rotation (degrees about the SMPL joint's x, then y, then z
// axes), for joints that sit off every axis. `exact` keeps the joint's
// frame as written instead of correcting it onto the source bones. The
// pelvis is aligned by the hip line and its up axis; `by-spine` aligns it by
// the first spine bone and the hip line instead (how the shipped model's
// Bandai data was converted).
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace relia::data {

struct JointMapEntry {
    std::string source;
    Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns: source axes along SMPL +x, +y, +z
    double twist_deg = 0.0;
    Eigen::Matrix3d rotate = Eigen::Matrix3d::Identity();  // the `rotate` option, in the SMPL joint's frame
    bool exact = false;
    bool pelvis_by_spine = false;  // the `by-spine` option
    int line = 0;                  // where it was written, for messages
};

// How a joint's position channels combine with its OFFSET: readers disagree.
enum class RootOffset : std::uint8_t { Auto, Replace, Add };

struct JointMap {
    std::optional<double> metres_per_unit;  // nullopt: chosen from the leg length
    RootOffset root_offset = RootOffset::Auto;
    std::array<std::optional<JointMapEntry>, kJointCount> joints;
    std::string name;  // the file (or built-in rig) it came from
};

// The tracked joints a map must drive: without them there is no input.
constexpr int kRequiredJoints[] = {joints::kPelvis, joints::kHead, joints::kLeftWrist, joints::kRightWrist};

// `name` appears in error messages with the line number. A UTF-8 byte-order
// mark at the start is skipped.
Result<JointMap> parse_joint_map(std::string_view text, std::string_view name);

// The maps built into relia (data/maps/RIG.map): "bandai" (the default),
// "cmu" and "mixamo"; nullopt for another name.
std::optional<std::string_view> builtin_joint_map_text(std::string_view rig);
std::string_view builtin_rig_names();  // "bandai, cmu, mixamo", for messages
std::string_view bandai_joint_map_text();

}  // namespace relia::data
