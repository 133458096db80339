// SPDX-License-Identifier: Apache-2.0
#include "relia/model/frame_model.hpp"

#include "relia/core/rotations.hpp"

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

bool BodyPose::finite() const
{
    for (int j = 0; j < kJointCount; ++j)
        if (!local_rotations[j].coeffs().allFinite() || !global_rotations[j].coeffs().allFinite() ||
            !positions[j].allFinite())
            return false;
    return root_translation.allFinite();
}

BodyPose BodyPose::from_local(const LocalPose& pose, const Skeleton& skeleton)
{
    const GlobalPose global = skeleton.forward(pose);
    BodyPose body;
    body.local_rotations = pose.rotations;
    body.global_rotations = global.rotations;
    body.positions = global.positions;
    body.root_translation = pose.root_position;
    return body;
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

}  // namespace relia::model
