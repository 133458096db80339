// SPDX-License-Identifier: Apache-2.0
#include "relia/model/anchoring.hpp"

#include "easing.hpp"
#include "two_bone_ik.hpp"

#include <algorithm>

namespace relia::model {

void Anchoring::reset()
{
    started_ = false;
    weight_.fill(0.0f);
}

void Anchoring::apply(const TrackerInput& input, std::uint8_t usable, BodyPose& pose)
{
    bool any = false;
    for (int r = 0; r < kAnchored; ++r) {
        const bool valid = (usable >> r) & 1u;
        if (valid) target_[r] = input.poses[r];
        const float step = (valid ? 1.0f : -1.0f) / static_cast<float>(kBlendFrames);
        weight_[r] = started_ ? std::clamp(weight_[r] + step, 0.0f, 1.0f) : (valid ? 1.0f : 0.0f);
        any = any || weight_[r] > 0.0f;
    }
    started_ = true;
    if (!any) return;
    // Eased, so that the fade starts and ends without a kick.
    Weights eased;
    for (int r = 0; r < kAnchored; ++r) eased[r] = smoothstep(weight_[r]);
    place(target_, eased, pose);
}

void Anchoring::place(const Targets& targets, const Weights& weights, BodyPose& pose)
{
    local_.rotations = pose.local_rotations;
    local_.root_position = pose.root_translation;
    global_.rotations = pose.global_rotations;  // the pose's own forward kinematics
    global_.positions = pose.positions;
    constexpr int kHead = static_cast<int>(TrackerRole::Head);
    if (weights[kHead] > 0.0f) anchor_head(targets[kHead], weights[kHead]);
    for (TrackerRole hand : {TrackerRole::LeftHand, TrackerRole::RightHand}) {
        const int r = static_cast<int>(hand);
        if (weights[r] > 0.0f) anchor_hand(hand, targets[r], weights[r]);
    }
    pose.local_rotations = local_.rotations;
    pose.root_translation = local_.root_position;
    pose.positions = global_.positions;
    pose.global_rotations = global_.rotations;
}

void Anchoring::anchor_head(const RigidPose& target, float weight)
{
    // The whole body moves: the network's shape is kept, only its place corrected.
    local_.root_position += weight * (target.position - global_.positions[joints::kHead]);
    const Eigen::Quaternionf facing = global_.rotations[joints::kHead].slerp(weight, target.orientation);
    local_.rotations[joints::kHead] = (global_.rotations[joints::kNeck].conjugate() * facing).normalized();
    forward();
}

void Anchoring::anchor_hand(TrackerRole hand, const RigidPose& target, float weight)
{
    const Limb& arm = hand == TrackerRole::LeftHand ? kLeftArm : kRightArm;
    const Eigen::Vector3f wrist = global_.positions[arm.end];
    const Eigen::Quaternionf forearm =
        reach(arm, skeleton_, wrist + weight * (target.position - wrist), global_, local_).middle_rotation;
    // The wrist as the arm now carries it, turned toward the controller.
    const Eigen::Quaternionf facing = (forearm * local_.rotations[arm.end]).slerp(weight, target.orientation);
    local_.rotations[arm.end] = (forearm.conjugate() * facing).normalized();
    forward();
}

}  // namespace relia::model
