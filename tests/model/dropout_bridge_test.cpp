// SPDX-License-Identifier: Apache-2.0
#include "relia/model/dropout_bridge.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace relia;
using namespace relia::model;

namespace {

constexpr int kLeftRole = 1;

// A hand moving at constant linear and angular velocity: frame t of it.
RigidPose swinging_hand(int t)
{
    const float s = static_cast<float>(t);
    RigidPose pose;
    pose.position = Eigen::Vector3f(0.3f, 1.2f, 0.1f) + s * Eigen::Vector3f(0.02f, -0.01f, 0.005f);
    pose.orientation =
        Eigen::Quaternionf(Eigen::AngleAxisf(0.05f * s, Eigen::Vector3f(0.3f, 1.0f, -0.2f).normalized()));
    return pose;
}

TrackerInput left_hand_only(const RigidPose& pose, bool valid)
{
    TrackerInput input;
    input.poses[kLeftRole] = pose;
    input.valid_mask = valid ? role_bit(kLeftRole) : 0;
    return input;
}

}  // namespace

TEST(DropoutBridge, ABriefDropOutIsCarriedOnAtTheLastVelocity)
{
    DropoutBridge bridge;
    for (int t = 0; t < 5; ++t) {
        TrackerInput input = left_hand_only(swinging_hand(t), true);
        EXPECT_EQ(bridge.apply(input), 0u) << "a measured tracker is left as it is";
        EXPECT_TRUE(input.poses[kLeftRole].position.isApprox(swinging_hand(t).position));
    }
    for (int t = 5; t < 5 + DropoutBridge::kMaxBridgedFrames; ++t) {
        TrackerInput input = left_hand_only(RigidPose{}, false);
        EXPECT_EQ(bridge.apply(input), role_bit(kLeftRole)) << t;
        EXPECT_TRUE(input.valid(kLeftRole));
        EXPECT_LT((input.poses[kLeftRole].position - swinging_hand(t).position).norm(), 1e-5f) << t;
        EXPECT_GT(std::abs(input.poses[kLeftRole].orientation.dot(swinging_hand(t).orientation)), 1.0f - 1e-6f) << t;
    }
    TrackerInput beyond = left_hand_only(RigidPose{}, false);
    EXPECT_EQ(bridge.apply(beyond), 0u) << "a longer loss is the network's";
    EXPECT_FALSE(beyond.valid(kLeftRole));
}

TEST(DropoutBridge, TheVelocityAcrossABridgedGapIsTheStepOverTheFramesBetween)
{
    DropoutBridge bridge;
    const auto feed = [&](int t, bool measured) {
        TrackerInput input = left_hand_only(measured ? swinging_hand(t) : RigidPose{}, measured);
        bridge.apply(input);
        return input.poses[kLeftRole];
    };
    feed(0, true);                               // one measurement: no velocity yet, so the
    for (int t = 1; t < 4; ++t) feed(t, false);  // bridge holds the hand at 1 to 3
    feed(4, true);
    // The velocity is the step from 0 to 4 over 4 frames; the prediction's
    // error at 4 (the hand held at 0) is eased out, kReturnErrorKept of it a frame.
    const Eigen::Vector3f step = swinging_hand(1).position - swinging_hand(0).position;
    const float kept = DropoutBridge::kReturnErrorKept * DropoutBridge::kReturnErrorKept;
    const Eigen::Vector3f expected =
        swinging_hand(4).position + step + kept * (swinging_hand(0).position - swinging_hand(4).position);
    EXPECT_LT((feed(5, false).position - expected).norm(), 1e-5f);
}

TEST(DropoutBridge, AReturnEasesThePredictionsErrorOutInsteadOfJumping)
{
    DropoutBridge bridge;
    const Eigen::Vector3f still(0.3f, 1.2f, 0.1f), moved = still + Eigen::Vector3f(0.05f, 0.0f, 0.0f);
    const auto feed = [&](const Eigen::Vector3f& position, bool measured) {
        TrackerInput input = left_hand_only({position, Eigen::Quaternionf::Identity()}, measured);
        bridge.apply(input);
        return input.poses[kLeftRole].position;
    };
    feed(still, true);
    feed(still, true);
    EXPECT_TRUE(feed(still, false).isApprox(still)) << "a still hand is predicted still";
    // It had moved 5 cm meanwhile: the fed hand gets there, the error shrinking by kReturnErrorKept a frame.
    float error = (moved - still).norm();
    for (int frame = 0; frame < 20; ++frame) {
        const float left = (feed(moved, true) - moved).norm();
        error *= DropoutBridge::kReturnErrorKept;
        EXPECT_NEAR(left, error, 1e-6f) << frame;
    }
    EXPECT_LT(error, 1e-7f);
}

TEST(DropoutBridge, NothingIsPredictedFromAPoseTheRuleRefusesOrBeforeAnyMeasurement)
{
    DropoutBridge bridge;
    TrackerInput input = left_hand_only(RigidPose{}, false);
    EXPECT_EQ(bridge.apply(input), 0u) << "never measured: nothing to carry on";
    const float nan = std::numeric_limits<float>::quiet_NaN();
    RigidPose broken = swinging_hand(1);
    broken.position.x() = nan;
    input = left_hand_only(broken, true);
    EXPECT_EQ(bridge.apply(input), 0u);
    input = left_hand_only(RigidPose{}, false);
    EXPECT_EQ(bridge.apply(input), 0u) << "the NaN pose was not taken as a measurement";

    input = left_hand_only(swinging_hand(2), true);
    bridge.apply(input);
    RigidPose unnormalised = swinging_hand(3);
    unnormalised.orientation.coeffs().setZero();
    input = left_hand_only(unnormalised, true);  // marked valid, but refused: bridged instead
    EXPECT_EQ(bridge.apply(input), role_bit(kLeftRole));
    EXPECT_TRUE(input.poses[kLeftRole].position.allFinite());
    EXPECT_NEAR(input.poses[kLeftRole].orientation.norm(), 1.0f, 1e-5f);
}

TEST(DropoutBridge, ResetForgetsTheTrackers)
{
    DropoutBridge bridge;
    TrackerInput input = left_hand_only(swinging_hand(0), true);
    bridge.apply(input);
    bridge.reset();
    input = left_hand_only(RigidPose{}, false);
    EXPECT_EQ(bridge.apply(input), 0u);
}
