// SPDX-License-Identifier: Apache-2.0
// Relia's body in Unity's frame, for the outputs that speak it (VMC, VRChat
// OSC). Relia's world is right-handed, +y up, metres; SMPL's body frame faces
// +z with +x the body's left. Unity is left-handed, +x right, +y up, +z
// forward. The conversions (docs/outputs.md, "Unity's frame"):
//
//   world positions      (x, y, z)        -> (x, y, -z)           Z = diag(1, 1, -1)
//   world rotations      R                -> Z R Z                (-qx, -qy, qz, qw)
//   SMPL local rotations L                -> X L X                (qx, -qy, -qz, qw), X = diag(-1, 1, 1)
//   SMPL global rotation G (a bone's)     -> Z G X                identity for a body standing facing -z
//   bone offsets         (x, y, z)        -> (-x, y, z)
//
// so that a Unity humanoid (identity rotations in its T-pose, facing +z)
// follows: Z G_parent X * X L X = Z G_child X.
#pragma once

#include "relia/core/rotations.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace relia::outputs::unity {

inline Eigen::Vector3f world_position(const Eigen::Vector3f& p) { return {p.x(), p.y(), -p.z()}; }
inline Eigen::Vector3f bone_offset(const Eigen::Vector3f& p) { return {-p.x(), p.y(), p.z()}; }

inline Eigen::Quaternionf local_rotation(const Eigen::Quaternionf& q) { return {q.w(), q.x(), -q.y(), -q.z()}; }

// Z G X = (Z G Z)(Z X), and Z X is a half turn about y.
inline Eigen::Quaternionf bone_rotation(const Eigen::Quaternionf& g)
{
    const Eigen::Quaternionf zgz(g.w(), -g.x(), -g.y(), g.z());
    return zgz * Eigen::Quaternionf(0.0f, 0.0f, 1.0f, 0.0f);
}

// Unity's Euler angles in degrees (x, y, z) of a Unity-frame rotation: the
// rotation is Y * X * Z (Quaternion.Euler's order), which VRChat reads.
inline Eigen::Vector3f euler_degrees(const Eigen::Quaternionf& q)
{
    constexpr auto kToDegrees = static_cast<float>(kDegreesPerRadian);
    const float x = q.x(), y = q.y(), z = q.z(), w = q.w();
    const float ex = std::asin(std::clamp(2.0f * (w * x - y * z), -1.0f, 1.0f));
    const float ey = std::atan2(2.0f * (x * z + w * y), 1.0f - 2.0f * (x * x + y * y));
    const float ez = std::atan2(2.0f * (x * y + w * z), 1.0f - 2.0f * (x * x + z * z));
    return {ex * kToDegrees, ey * kToDegrees, ez * kToDegrees};
}

}  // namespace relia::outputs::unity
