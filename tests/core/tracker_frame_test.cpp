// SPDX-License-Identifier: Apache-2.0
// The one plausibility rule and the validity mask of a tracker frame.
#include "relia/core/tracker_frame.hpp"

#include <gtest/gtest.h>

#include <limits>

using namespace relia;

namespace {

TEST(PlausibilityRule, RefusesWhatIsNoPoseAndNormalisesWhatNearlyIs)
{
    // A quaternion that is not a rotation, and one that is merely a little off.
    RigidPose squashed;
    squashed.position = Eigen::Vector3f(0, 1.6f, 0);
    squashed.orientation = Eigen::Quaternionf(0.5f, 0, 0, 0);
    EXPECT_FALSE(make_plausible(squashed, 10.0f));
    RigidPose nearly;
    nearly.orientation = Eigen::Quaternionf(1.005f, 0, 0, 0);
    EXPECT_TRUE(make_plausible(nearly, 10.0f));
    EXPECT_FLOAT_EQ(nearly.orientation.norm(), 1.0f);
    // Just outside the documented tolerance.
    RigidPose off;
    off.orientation = Eigen::Quaternionf(1.0f + 1.5f * kUnitQuaternionTolerance, 0, 0, 0);
    EXPECT_FALSE(make_plausible(off, 10.0f));

    RigidPose far;
    far.position = Eigen::Vector3f(0, 0, 10.5f);
    EXPECT_FALSE(make_plausible(far, 10.0f));
    EXPECT_TRUE(make_plausible(far, 11.0f));
    RigidPose poisoned;
    poisoned.position.x() = std::numeric_limits<float>::quiet_NaN();
    EXPECT_FALSE(make_plausible(poisoned, 10.0f));
    RigidPose zero;
    zero.orientation.coeffs().setZero();
    EXPECT_FALSE(make_plausible(zero, 10.0f));

    // Why, and the distance from a play space's centre; 0: no distance limit.
    const Eigen::Vector3f arena(30.0f, 0.0f, 0.0f);
    RigidPose in_arena;
    in_arena.position = Eigen::Vector3f(35.0f, 1.6f, 0.0f);
    EXPECT_EQ(check_plausible(in_arena, 10.0f, arena), Refusal::None);
    EXPECT_EQ(check_plausible(in_arena, 10.0f, Eigen::Vector3f::Zero()), Refusal::TooFar);
    EXPECT_EQ(check_plausible(in_arena, 0.0f, Eigen::Vector3f::Zero()), Refusal::None);
    EXPECT_EQ(check_plausible(poisoned, 0.0f, Eigen::Vector3f::Zero()), Refusal::NotFinite);
    EXPECT_EQ(check_plausible(zero, 0.0f, Eigen::Vector3f::Zero()), Refusal::NotARotation);
    RefusalCounts counts;
    counts.add(0, Refusal::TooFar);
    counts.add(0, Refusal::TooFar);
    counts.add(2, Refusal::NotFinite);
    counts.add(1, Refusal::None);
    EXPECT_EQ(counts.total(), 3u);
    EXPECT_EQ(counts.describe(), "head 2 too far, right_hand 1 not finite");
}

TEST(TrackerFrame, ValidityMaskHasABitPerValidRole)
{
    TrackerFrame frame;
    EXPECT_EQ(frame.validity_mask(), 0u);
    frame[TrackerRole::LeftHand].flags = kTrackerValid;
    frame[TrackerRole::Pelvis].flags = kTrackerValid;
    EXPECT_EQ(frame.validity_mask(), (1u << 1) | (1u << 3));
}

}  // namespace
