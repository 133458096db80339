// SPDX-License-Identifier: Apache-2.0
#include "relia/core/skeleton.hpp"

#include <gtest/gtest.h>
#include <numbers>

using namespace relia;
using Eigen::Vector3f;

namespace {
Eigen::Quaternionf about(const Vector3f& axis, float degrees)
{
    return Eigen::Quaternionf(Eigen::AngleAxisf(degrees * std::numbers::pi_v<float> / 180.0f, axis.normalized()));
}
}  // namespace

TEST(Skeleton, ParentsComeBeforeChildrenAndNamesResolve)
{
    for (int j = 1; j < kJointCount; ++j) EXPECT_LT(kParents[j], j);
    EXPECT_EQ(joint_index("left_wrist"), 20);
    EXPECT_EQ(joint_index("head"), 15);
    EXPECT_FALSE(joint_index("tail"));
    EXPECT_EQ(kTrackerJoint[static_cast<int>(TrackerRole::RightHand)], 21);
}

TEST(Skeleton, RestPoseReproducesTheSmplJoints)
{
    const Skeleton skeleton;
    const Vector3f root(0.1f, 0.95f, -0.2f);
    const GlobalPose g = skeleton.forward(LocalPose::rest(root));
    // Head: J15 - J0 = (0.006785, 0.575905, 0.008313) from the reference table.
    EXPECT_TRUE(g.positions[15].isApprox(root + Vector3f(0.006785f, 0.575905f, 0.008313f), 1e-5f));
    // Left wrist: J20 - J0.
    EXPECT_TRUE(g.positions[20].isApprox(root + Vector3f(0.683079f, 0.445498f, -0.071764f), 1e-5f));
    for (const auto& q : g.rotations) EXPECT_TRUE(q.isApprox(Eigen::Quaternionf::Identity()));
}

TEST(Skeleton, LeftShoulderQuarterTurnSwingsTheArmDown)
{
    // Rotating the left shoulder by -90 degrees about +z turns the arm (along
    // +x in the T-pose) to point down -y; elbow and wrist follow, hand-computed.
    const Skeleton skeleton;
    LocalPose pose = LocalPose::rest();
    pose.rotations[16] = about(Vector3f::UnitZ(), -90.0f);
    const GlobalPose g = skeleton.forward(pose);
    const Vector3f shoulder = g.positions[16];
    // Shoulder -> elbow offset in rest: J18 - J16 = (0.259612, -0.012772, -0.027456).
    EXPECT_TRUE((g.positions[18] - shoulder).isApprox(Vector3f(-0.012772f, -0.259612f, -0.027456f), 1e-5f));
    // Shoulder -> wrist: J20 - J16 = (0.508846, -0.003786, -0.028627).
    EXPECT_TRUE((g.positions[20] - shoulder).isApprox(Vector3f(-0.003786f, -0.508846f, -0.028627f), 1e-5f));
    EXPECT_TRUE(g.rotations[20].isApprox(pose.rotations[16], 1e-6f));
    // The right side is untouched.
    EXPECT_TRUE(g.positions[21].isApprox(skeleton.rest_joints()[21], 1e-6f));
}

TEST(Skeleton, RootRotationTurnsTheWholeBody)
{
    const Skeleton skeleton;
    LocalPose pose = LocalPose::rest();
    pose.rotations[0] = about(Vector3f::UnitY(), 180.0f);  // face -z
    const GlobalPose g = skeleton.forward(pose);
    const Vector3f head = skeleton.rest_joints()[15];
    EXPECT_TRUE(g.positions[15].isApprox(Vector3f(-head.x(), head.y(), -head.z()), 1e-5f));
    EXPECT_TRUE(g.rotations[15].isApprox(pose.rotations[0], 1e-6f));
}

TEST(Skeleton, HeightScaleScalesEveryBone)
{
    const Skeleton mean;
    const Skeleton tall = Skeleton::for_height(1.90f);
    EXPECT_NEAR(tall.scale(), 1.90f / Skeleton::kMeanShapeHeight, 1e-6f);
    for (int j = 1; j < kJointCount; ++j)
        EXPECT_TRUE(tall.bone_offset(j).isApprox(tall.scale() * mean.bone_offset(j), 1e-6f));
    EXPECT_NEAR(tall.rest_pelvis_height(), tall.scale() * mean.rest_pelvis_height(), 1e-5f);
    // Standing in the rest pose on the floor, the head joint is 10 cm below the
    // stated height.
    const GlobalPose g = tall.forward(LocalPose::rest(Vector3f(0, tall.rest_pelvis_height(), 0)));
    EXPECT_NEAR(g.positions[15].y() + 0.10f * tall.scale(), 1.90f, 1e-4f);
}
