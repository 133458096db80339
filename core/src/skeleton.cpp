// SPDX-License-Identifier: Apache-2.0
#include "relia/core/skeleton.hpp"

#include <algorithm>

namespace relia {
namespace {

// SMPL neutral body, betas = 0, rest-pose joint locations in metres
// (the SMPL model, smpl.is.tue.mpg.de; docs/conventions.md).
constexpr float kSmplRestJoints[kJointCount][3] = {
    {-0.001795f, -0.223333f, 0.028219f}, {0.067725f, -0.314740f, 0.021404f},  {-0.069466f, -0.313855f, 0.023899f},
    {-0.004328f, -0.114370f, 0.001523f}, {0.102001f, -0.689938f, 0.016908f},  {-0.107756f, -0.696424f, 0.015049f},
    {0.001159f, 0.020810f, 0.002615f},   {0.088406f, -1.087899f, -0.026785f}, {-0.091982f, -1.094839f, -0.027263f},
    {0.002616f, 0.073732f, 0.028040f},   {0.114764f, -1.143690f, 0.092503f},  {-0.117354f, -1.142983f, 0.096085f},
    {-0.000162f, 0.287603f, -0.014817f}, {0.081461f, 0.195482f, -0.006050f},  {-0.079143f, 0.192565f, -0.010575f},
    {0.004990f, 0.352572f, 0.036532f},   {0.172438f, 0.225951f, -0.014918f},  {-0.175155f, 0.225116f, -0.019719f},
    {0.432050f, 0.213179f, -0.042374f},  {-0.428897f, 0.211787f, -0.041119f}, {0.681284f, 0.222165f, -0.043545f},
    {-0.684196f, 0.219560f, -0.046679f},
};
constexpr float kSoleBelowFootJoint = 0.03f;
constexpr int kLeftFoot = 10;
constexpr int kRightFoot = 11;

}  // namespace

std::optional<int> joint_index(std::string_view name)
{
    const auto it = std::find(kJointNames.begin(), kJointNames.end(), name);
    if (it == kJointNames.end()) return std::nullopt;
    return static_cast<int>(it - kJointNames.begin());
}

LocalPose LocalPose::rest(const Eigen::Vector3f& root_position)
{
    LocalPose pose;
    pose.rotations.fill(Eigen::Quaternionf::Identity());
    pose.root_position = root_position;
    return pose;
}

Skeleton::Skeleton(float scale) : scale_(scale)
{
    const Eigen::Vector3f pelvis(kSmplRestJoints[0]);
    for (int j = 0; j < kJointCount; ++j) rest_[j] = scale * (Eigen::Vector3f(kSmplRestJoints[j]) - pelvis);
    for (int j = 0; j < kJointCount; ++j)
        offsets_[j] = kParents[j] < 0 ? Eigen::Vector3f::Zero() : Eigen::Vector3f(rest_[j] - rest_[kParents[j]]);
}

Skeleton Skeleton::for_height(float height_m) { return Skeleton(height_m / kMeanShapeHeight); }

float Skeleton::rest_pelvis_height() const
{
    return -std::min(rest_[kLeftFoot].y(), rest_[kRightFoot].y()) + scale_ * kSoleBelowFootJoint;
}

void Skeleton::forward(const LocalPose& local, GlobalPose& global) const
{
    global.rotations[0] = local.rotations[0].normalized();
    global.positions[0] = local.root_position;
    for (int j = 1; j < kJointCount; ++j) {
        const int p = kParents[j];
        global.rotations[j] = (global.rotations[p] * local.rotations[j]).normalized();
        global.positions[j] = global.positions[p] + global.rotations[p] * offsets_[j];
    }
}

GlobalPose Skeleton::forward(const LocalPose& local) const
{
    GlobalPose global;
    forward(local, global);
    return global;
}

}  // namespace relia
