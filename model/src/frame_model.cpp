#include "relia/model/frame_model.hpp"

#include "relia/model/rotations.hpp"

#include <bit>

namespace relia::model {

BodyPose BodyPose::rest()
{
    const Skeleton skeleton;
    const GlobalPose rest = skeleton.forward(LocalPose::rest(Eigen::Vector3f(0, skeleton.rest_pelvis_height(), 0)));
    BodyPose pose;
    for (int j = 0; j < kJointCount; ++j) {
        pose.local_rotations[j] = pose.global_rotations[j] = Eigen::Quaternionf::Identity();
        pose.positions[j] = rest.positions[j];
    }
    pose.root_translation = rest.positions[0];
    return pose;
}

void FrameModel::run(std::span<const TrackerInput> inputs, std::vector<BodyPose>& poses)
{
    reset();
    poses.clear();
    for (const TrackerInput& input : inputs) poses.push_back(step(input));
}

void decode_body(const Decoded& decoded, const CanonicalFrame& frame, const Skeleton& skeleton,
                 std::array<Eigen::Matrix3f, kJointCount>& rotations,
                 std::array<Eigen::Vector3f, kJointCount>& decoded_positions, GlobalPose& scratch, BodyPose& pose)
{
    const Eigen::Matrix3f to_world = frame.rotation();
    LocalPose local;
    for (int j = 0; j < kJointCount; ++j) {
        const Vec6<float> sixd = decoded.row(j).head<6>().transpose();
        Eigen::Matrix3f rotation = matrix_from_sixd(sixd);
        if (j == 0) rotation = to_world * rotation;
        rotations[j] = rotation;
        decoded_positions[j] = to_world * decoded.row(j).tail<3>().transpose() + frame.origin;
        local.rotations[j] = Eigen::Quaternionf(rotation).normalized();
    }
    local.root_position = decoded_positions[0];
    skeleton.forward(local, scratch);
    pose.local_rotations = local.rotations;
    pose.positions = scratch.positions;
    pose.global_rotations = scratch.rotations;
    pose.root_translation = local.root_position;
}

HoldLastPose::HoldLastPose(std::unique_ptr<FrameModel> inner, int trackers)
    : inner_(std::move(inner)), all_valid_(static_cast<std::uint8_t>((1u << trackers) - 1u))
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

}  // namespace relia::model
