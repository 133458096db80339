// SPDX-License-Identifier: Apache-2.0
// Two-bone inverse kinematics of a limb (shoulder-elbow-wrist, hip-knee-ankle),
// shared by the anchoring of the hands and the grounding of the feet.
#pragma once

#include "relia/core/skeleton.hpp"

#include <Eigen/Geometry>
#include <array>

namespace relia::model {

struct Limb {
    int parent, root, middle, end;  // e.g. collar, shoulder, elbow, wrist
    // The middle joint's hinge axis in its own frame (SMPL's rest frame): a
    // positive turn about it bends the limb the way it flexes.
    float hinge_x, hinge_y, hinge_z;
    // A true hinge (the knee) bends about that axis only; otherwise (the
    // elbow, whose plane the shoulder's turn sets) the limb keeps its own
    // bend plane and the hinge decides it only as the limb nears straight.
    bool hinge_only;
};

// SMPL's limbs. The elbow's hinge axis is its -y (left) or +y (right) in the
// rest frame; the knee flexes about its +x (the shin swings back).
inline constexpr Limb kLeftArm{
    joints::kLeftCollar, joints::kLeftShoulder, joints::kLeftElbow, joints::kLeftWrist, 0, -1, 0, false};
inline constexpr Limb kRightArm{
    joints::kRightCollar, joints::kRightShoulder, joints::kRightElbow, joints::kRightWrist, 0, 1, 0, false};
inline constexpr std::array<Limb, 2> kLegs = {
    Limb{joints::kPelvis, joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle, 1, 0, 0, true},
    Limb{joints::kPelvis, joints::kRightHip, joints::kRightKnee, joints::kRightAnkle, 1, 0, 0, true}};

// Distance in the floor's plane (x, z): how far a foot has moved or stands from a spot.
inline float horizontal_distance(const Eigen::Vector3f& a, const Eigen::Vector3f& b)
{
    return Eigen::Vector2f(a.x() - b.x(), a.z() - b.z()).norm();
}

struct LimbReach {
    Eigen::Quaternionf middle_rotation;  // the middle joint's new global rotation
    bool reached = true;                 // false: the goal was out of reach and the limb points at it
};

// Turns the limb's root and middle joints so that its end lands on `goal`:
// the middle joint bends as `Limb::hinge_only` says, the root then aims the
// bent limb at the goal (to a fraction of a millimetre); a goal beyond
// reach gets the limb straightened toward it, short of quite straight (0.1 %),
// where the middle's angle would turn float rounding into visible turns.
// `global` is the pose before the turn (forward kinematics of `local`); the
// root's and middle's local rotations in `local` are replaced, and nothing
// else: the caller sets the end's own rotation and runs forward kinematics.
LimbReach reach(const Limb& limb, const Skeleton& skeleton, const Eigen::Vector3f& goal, const GlobalPose& global,
                LocalPose& local);

}  // namespace relia::model
