// SPDX-License-Identifier: Apache-2.0
#include "relia/eval/reference_models.hpp"

#include "relia/model/features.hpp"

#include <bit>

namespace relia::eval {

using model::BodyPose;
using model::CanonicalFrame;
using model::FrameModel;
using model::TrackerInput;

HoldLastPose::HoldLastPose(std::unique_ptr<FrameModel> inner, int trackers)
    : inner_(std::move(inner)),
      all_valid_(static_cast<std::uint8_t>((1u << trackers) - 1u))
{
    reset();
}

const BodyPose& HoldLastPose::step(const TrackerInput& input)
{
    if ((input.valid_mask & all_valid_) != all_valid_) {
        pose_.valid_trackers = std::popcount(static_cast<unsigned>(input.valid_mask & all_valid_));
        pose_.predicted = true;
        return pose_;  // frozen
    }
    pose_ = inner_->step(input);
    return pose_;
}

void HoldLastPose::reset()
{
    inner_->reset();
    pose_ = BodyPose::rest();
}

const BodyPose& RestPoseFollowingHead::step(const TrackerInput& input)
{
    const int head = static_cast<int>(TrackerRole::Head);
    pose_.valid_trackers = std::popcount(static_cast<unsigned>(input.valid_mask));
    pose_.predicted = !input.valid(head);
    if (!input.valid(head)) return pose_;  // stays where the head was last seen
    const CanonicalFrame heading = CanonicalFrame::from_head(input.poses[head]);
    const Eigen::Quaternionf turn(heading.rotation());
    const BodyPose& rest = rest_;
    const Eigen::Vector3f head_offset = rest.positions[kTrackerJoint[head]] - rest.root_translation;
    pose_.root_translation = input.poses[head].position - turn * head_offset;
    for (int j = 0; j < kJointCount; ++j) {
        pose_.positions[j] = pose_.root_translation + turn * (rest.positions[j] - rest.root_translation);
        pose_.global_rotations[j] = turn;
        pose_.local_rotations[j] = j == 0 ? turn : Eigen::Quaternionf::Identity();
    }
    return pose_;
}

void RestPoseFollowingHead::reset() { pose_ = rest_; }

}  // namespace relia::eval
