// SPDX-License-Identifier: Apache-2.0
#include "relia/model/transition_blend.hpp"

#include "easing.hpp"

namespace relia::model {

void TransitionBlend::apply(std::uint8_t usable, BodyPose& pose)
{
    bool returned = false;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        const bool valid = (usable >> r) & 1u;
        returned = returned || (valid && lost_for_[r] >= kMinLostFrames);
        lost_for_[r] = valid ? 0 : lost_for_[r] + 1;
    }
    if (started_ && returned) frames_into_blend_ = 0;
    started_ = true;
    if (frames_into_blend_ < kBlendFrames) {
        ++frames_into_blend_;
        const float t = static_cast<float>(frames_into_blend_) / static_cast<float>(kBlendFrames);
        const float follow = smoothstep(t);  // of the way to the network's pose
        for (int j = 0; j < kJointCount; ++j)
            local_.rotations[j] = previous_rotations_[j].slerp(follow, pose.local_rotations[j]).normalized();
        local_.root_position = previous_root_ + follow * (pose.root_translation - previous_root_);
        skeleton_.forward(local_, global_);
        pose.local_rotations = local_.rotations;
        pose.root_translation = local_.root_position;
        pose.positions = global_.positions;
        pose.global_rotations = global_.rotations;
    }
    previous_rotations_ = pose.local_rotations;
    previous_root_ = pose.root_translation;
}

}  // namespace relia::model
