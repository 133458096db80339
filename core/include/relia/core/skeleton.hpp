// SPDX-License-Identifier: Apache-2.0
// The SMPL 22-joint body skeleton (neutral mean shape, betas = 0) and its
// forward kinematics.
//
// World frame of the whole project: right-handed, +y up, metres, floor at
// y = 0 (the OpenXR stage convention). SMPL's rest pose is a T-pose with every
// global rotation the identity; in it +x points to the subject's left, +y up
// and +z forward.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace relia {

inline constexpr int kJointCount = 22;

// Parent of each joint; -1 for the root (pelvis). Parents come before children.
inline constexpr std::array<int, kJointCount> kParents = {-1, 0, 0, 0, 1,  2,  3,  4,  5,  6,  7,
                                                          8,  9, 9, 9, 12, 13, 14, 16, 17, 18, 19};

inline constexpr std::array<std::string_view, kJointCount> kJointNames = {
    "pelvis",     "left_hip",    "right_hip",    "spine1",     "left_knee",     "right_knee",
    "spine2",     "left_ankle",  "right_ankle",  "spine3",     "left_foot",     "right_foot",
    "neck",       "left_collar", "right_collar", "head",       "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist",   "right_wrist"};

std::optional<int> joint_index(std::string_view name);

// SMPL-22 joint indices by name, in kJointNames order.
namespace joints {
inline constexpr int kPelvis = 0, kLeftHip = 1, kRightHip = 2, kSpine1 = 3, kLeftKnee = 4, kRightKnee = 5, kSpine2 = 6,
                     kLeftAnkle = 7, kRightAnkle = 8, kSpine3 = 9, kLeftFoot = 10, kRightFoot = 11, kNeck = 12,
                     kLeftCollar = 13, kRightCollar = 14, kHead = 15, kLeftShoulder = 16, kRightShoulder = 17,
                     kLeftElbow = 18, kRightElbow = 19, kLeftWrist = 20, kRightWrist = 21;
}  // namespace joints

// The body parts a tracker can be worn on, and the SMPL joint each measures.
enum class TrackerRole : std::uint8_t { Head = 0, LeftHand = 1, RightHand = 2, Pelvis = 3 };
inline constexpr int kTrackerRoleCount = 4;
inline constexpr std::array<int, kTrackerRoleCount> kTrackerJoint = {joints::kHead, joints::kLeftWrist,
                                                                     joints::kRightWrist, joints::kPelvis};
inline constexpr std::array<std::string_view, kTrackerRoleCount> kTrackerRoleNames = {"head", "left_hand", "right_hand",
                                                                                      "pelvis"};

struct RigidPose {
    Eigen::Vector3f position = Eigen::Vector3f::Zero();
    Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
};

// Where a headset's view pose (midway between the eyes) is in the head
// joint's frame: SMPL's head joint sits at the top of the neck, about at eye
// level (the mean shape's eyes are 10-11 cm below the top of its head, the
// joint 10 cm) and about 9 cm behind the eyes. The runtime's driver places
// the head joint by it, and SolarXR's HEAD bone starts from it.
inline const Eigen::Vector3f kEyesInHeadJoint(0.0f, -0.01f, 0.09f);

// A body pose as recordings store it: the local rotation of every joint
// relative to its parent (joint 0's is the global root orientation) and the
// world position of the pelvis joint.
struct LocalPose {
    std::array<Eigen::Quaternionf, kJointCount> rotations;
    Eigen::Vector3f root_position = Eigen::Vector3f::Zero();

    static LocalPose rest(const Eigen::Vector3f& root_position = Eigen::Vector3f::Zero());
};

// The same pose after forward kinematics: global rotations and positions.
struct GlobalPose {
    std::array<Eigen::Quaternionf, kJointCount> rotations;
    std::array<Eigen::Vector3f, kJointCount> positions;

    RigidPose joint(int index) const { return {positions[index], rotations[index]}; }
};

class Skeleton {
public:
    // Approximate standing height (top of head to floor) of the mean shape:
    // head joint to the lowest foot joint, plus 3 cm down to the sole and 10 cm
    // up to the top of the head. The SMPL mesh itself is not used.
    static constexpr float kMeanShapeHeight = 1.62626f;

    // The mean shape scaled uniformly by `scale` (1 = the SMPL mean shape).
    explicit Skeleton(float scale = 1.0f);
    // The mean shape scaled so that its standing height is `height_m`.
    static Skeleton for_height(float height_m);

    float scale() const { return scale_; }
    // Rest-pose joint positions relative to the pelvis joint (T-pose).
    const std::array<Eigen::Vector3f, kJointCount>& rest_joints() const { return rest_; }
    // rest_joints()[i] - rest_joints()[parent(i)]; zero for the root.
    const Eigen::Vector3f& bone_offset(int joint) const { return offsets_[joint]; }
    // Height of the pelvis joint above the floor when standing in the rest pose.
    float rest_pelvis_height() const;

    // Global rotations and positions from local rotations; allocates nothing.
    void forward(const LocalPose& local, GlobalPose& global) const;
    GlobalPose forward(const LocalPose& local) const;

private:
    float scale_;
    std::array<Eigen::Vector3f, kJointCount> rest_;
    std::array<Eigen::Vector3f, kJointCount> offsets_;
};

}  // namespace relia
