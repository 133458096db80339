// SPDX-License-Identifier: Apache-2.0
// A run's first weights: the pelvis model grown from the head-and-hands one
// starts out computing exactly what that one did.
#include "relia/train/initial_weights.hpp"
#include "relia/model/animator.hpp"

#include "random_weights.hpp"

#include <gtest/gtest.h>

using namespace relia;
using namespace relia::model;

TEST(InitialWeights, ThePelvisModelGrownFromTheThreeTrackerOneGivesTheSameBody)
{
    const Weights three = relia::testing::random_weights(*find_config("default"), 11, 0.1f);
    Result<Weights> grown = train::initial_weights_for(three, *find_config("default-pelvis"));
    ASSERT_TRUE(grown) << grown.error().message;
    ASSERT_EQ(grown->config.trackers, 4u);
    Animator original(three), pelvis(*grown);
    ASSERT_FALSE(original.uses_pelvis());
    ASSERT_TRUE(pelvis.uses_pelvis());
    original.set_corrections(false);
    pelvis.set_corrections(false);
    double worst = 0;
    for (int f = 0; f < 120; ++f) {
        TrackerInput in;
        in.valid_mask = f % 30 < 25 ? 0b1111 : 0b0001;
        in.poses[0].position = Eigen::Vector3f(0.01f * f, 1.6f, 0.0f);
        in.poses[1].position = Eigen::Vector3f(-0.3f, 1.1f + 0.1f * std::sin(0.1f * f), 0.1f);
        in.poses[2].position = Eigen::Vector3f(0.3f, 1.0f, 0.1f * std::cos(0.1f * f));
        in.poses[3].position = Eigen::Vector3f(0.01f * f, 0.95f, 0.0f);  // the pelvis: ignored until trained
        const BodyPose& a = original.step(in);
        const BodyPose& b = pelvis.step(in);
        for (int j = 0; j < kJointCount; ++j) worst = std::max(worst, double((a.positions[j] - b.positions[j]).norm()));
    }
    EXPECT_LT(worst, 1e-5);
    EXPECT_GT(original.pose().positions[20].norm(), 0.1);  // a body, not zeros
}

TEST(InitialWeights, TheSameConfigIsKeptAndAnyOtherPairRefused)
{
    const Weights tiny = relia::testing::random_weights(*find_config("tiny"), 2, 0.1f);
    Result<Weights> same = train::initial_weights_for(tiny, *find_config("tiny"));
    ASSERT_TRUE(same);
    EXPECT_EQ(same->tensors[0].values, tiny.tensors[0].values);
    Result<Weights> other = train::initial_weights_for(tiny, *find_config("default-pelvis"));
    ASSERT_FALSE(other);
    EXPECT_NE(other.error().message.find("\"tiny\""), std::string::npos) << other.error().message;
    EXPECT_NE(other.error().message.find("\"default-pelvis\""), std::string::npos) << other.error().message;
    const Weights pelvis = relia::testing::random_weights(*find_config("default-pelvis"), 2, 0.1f);
    EXPECT_FALSE(train::initial_weights_for(pelvis, *find_config("default")));  // one tracker fewer: no
}
