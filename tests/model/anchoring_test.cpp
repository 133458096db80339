// SPDX-License-Identifier: Apache-2.0
#include "relia/model/anchoring.hpp"
#include "random_weights.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/transition_blend.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace relia;
using namespace relia::model;

namespace {

constexpr int kHeadRole = 0, kLeftRole = 1, kRightRole = 2;

// A body pose from local rotations as the animator publishes it.
BodyPose body(const LocalPose& local) { return BodyPose::from_local(local); }

Eigen::Quaternionf random_turn(std::mt19937& rng, float max_angle)
{
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const Eigen::Vector3f axis = Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized();
    return Eigen::Quaternionf(Eigen::AngleAxisf(max_angle * u(rng), axis));
}

LocalPose random_pose(std::mt19937& rng)
{
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.1f, 0.93f, -0.2f));
    for (int j = 0; j < kJointCount; ++j) pose.rotations[j] = random_turn(rng, 0.6f);
    return pose;
}

TrackerInput trackers_of(const GlobalPose& g)
{
    TrackerInput in;
    for (int r = 0; r < 3; ++r) {
        in.poses[r] = g.joint(kTrackerJoint[r]);
        in.valid_mask |= role_bit(r);
    }
    return in;
}

float degrees(const Eigen::Quaternionf& a, const Eigen::Quaternionf& b) { return a.angularDistance(b) * 57.29578f; }

}  // namespace

TEST(Anchoring, PutsTheHeadAndWristsOnTheirTrackers)
{
    // The network's body (A) against where the trackers are (B: every joint
    // turned up to 20 degrees more, the body 6 cm off): after anchoring, A's
    // head and wrists are B's, to 1 mm and 0.01 degrees.
    std::mt19937 rng(3);
    const Skeleton skeleton;
    int reachable = 0;
    for (int trial = 0; trial < 200; ++trial) {
        const LocalPose a = random_pose(rng);
        LocalPose b = a;
        for (auto& q : b.rotations) q = (q * random_turn(rng, 0.35f)).normalized();
        b.root_position += Eigen::Vector3f(0.06f, -0.03f, 0.04f);
        const GlobalPose truth = skeleton.forward(b);
        BodyPose pose = body(a);
        Anchoring anchoring;
        const TrackerInput in = trackers_of(truth);
        anchoring.apply(in, in.valid_mask, pose);
        // The published pose is consistent: positions are the FK of its rotations.
        const BodyPose again = body({pose.local_rotations, pose.root_translation});
        for (int j = 0; j < kJointCount; ++j) ASSERT_LT((again.positions[j] - pose.positions[j]).norm(), 1e-5f);
        EXPECT_LT((pose.positions[joints::kHead] - truth.positions[joints::kHead]).norm(), 1e-3f) << trial;
        EXPECT_LT(degrees(pose.global_rotations[joints::kHead], truth.rotations[joints::kHead]), 0.01f);
        for (int wrist : {joints::kLeftWrist, joints::kRightWrist}) {
            // Within the arm's reach of the anchored shoulder, the wrist lands on its target.
            const int shoulder = wrist - 4;
            const float arm = skeleton.bone_offset(wrist - 2).norm() + skeleton.bone_offset(wrist).norm();
            if ((truth.positions[wrist] - pose.positions[shoulder]).norm() > arm - 1e-3f) continue;
            ++reachable;
            EXPECT_LT((pose.positions[wrist] - truth.positions[wrist]).norm(), 1e-3f) << trial << " " << wrist;
            EXPECT_LT(degrees(pose.global_rotations[wrist], truth.rotations[wrist]), 0.01f);
        }
        // The legs are not touched, only moved with the body.
        const Eigen::Vector3f moved = pose.root_translation - a.root_position;
        const GlobalPose before = skeleton.forward(a);
        EXPECT_LT((pose.positions[joints::kLeftAnkle] - before.positions[joints::kLeftAnkle] - moved).norm(), 1e-5f);
    }
    EXPECT_GT(reachable, 150);  // of 400 wrists
}

TEST(Anchoring, UnreachableHandsStraightenTheArmTowardThemWithoutNaN)
{
    const Skeleton skeleton;
    const LocalPose rest = LocalPose::rest(Eigen::Vector3f(0, 0.93f, 0));
    const GlobalPose g = skeleton.forward(rest);
    for (const Eigen::Vector3f& far : {Eigen::Vector3f(3.0f, 1.4f, 2.0f), Eigen::Vector3f(-0.1f, -2.0f, 0.05f),
                                       Eigen::Vector3f(0.0f, 50.0f, 0.0f)}) {
        BodyPose pose = body(rest);
        TrackerInput in = trackers_of(g);
        in.poses[kLeftRole].position = far;
        Anchoring anchoring;
        anchoring.apply(in, in.valid_mask, pose);
        for (int j = 0; j < kJointCount; ++j) {
            ASSERT_TRUE(pose.positions[j].allFinite()) << j;
            ASSERT_TRUE(pose.local_rotations[j].coeffs().allFinite()) << j;
        }
        const Eigen::Vector3f shoulder = pose.positions[joints::kLeftShoulder],
                              wrist = pose.positions[joints::kLeftWrist];
        const float arm =
            skeleton.bone_offset(joints::kLeftElbow).norm() + skeleton.bone_offset(joints::kLeftWrist).norm();
        EXPECT_NEAR((wrist - shoulder).norm(), arm, 1e-3f);                                      // straight
        EXPECT_GT((wrist - shoulder).normalized().dot((far - shoulder).normalized()), 0.9999f);  // toward the target
    }
    // A target on the shoulder itself, and one along a straight arm: finite.
    BodyPose pose = body(rest);
    TrackerInput in = trackers_of(g);
    in.poses[kLeftRole].position = g.positions[joints::kLeftShoulder];
    in.poses[kRightRole].position = g.positions[joints::kRightShoulder] +
                                    0.7f * (g.positions[joints::kRightWrist] - g.positions[joints::kRightShoulder]);
    Anchoring anchoring;
    anchoring.apply(in, in.valid_mask, pose);
    for (int j = 0; j < kJointCount; ++j) ASSERT_TRUE(pose.positions[j].allFinite()) << j;
    // The straight right arm bent to reach the nearer target.
    EXPECT_LT((pose.positions[joints::kRightWrist] - in.poses[kRightRole].position).norm(), 1e-3f);
}

TEST(Anchoring, ALostTrackerFadesOutAndAReturningOneFadesIn)
{
    std::mt19937 rng(5);
    const Skeleton skeleton;
    const LocalPose network = random_pose(rng);
    LocalPose tracked = network;
    tracked.root_position += Eigen::Vector3f(0.0f, 0.0f, 0.1f);  // the trackers 10 cm ahead of the network's body
    const TrackerInput in = trackers_of(skeleton.forward(tracked));
    const Eigen::Vector3f raw = body(network).positions[joints::kHead];
    Anchoring anchoring;
    std::vector<float> gap;  // head's distance from the network's head, per frame
    for (int frame = 0; frame < 60; ++frame) {
        const bool valid = frame < 10 || frame >= 30;
        BodyPose pose = body(network);
        anchoring.apply(in, valid ? in.valid_mask : std::uint8_t(0), pose);
        gap.push_back((pose.positions[joints::kHead] - raw).norm());
    }
    EXPECT_NEAR(gap[0], 0.1f, 1e-4f);  // anchored at once at the start
    for (int frame = 10; frame < 10 + Anchoring::kBlendFrames; ++frame) {
        EXPECT_LT(gap[frame], gap[frame - 1]) << frame;                                         // fading out,
        EXPECT_LT(gap[frame - 1] - gap[frame], 1.5f * 0.1f / Anchoring::kBlendFrames + 1e-4f);  // no jump
    }
    EXPECT_LT(gap[29], 1e-5f);  // the network's own body while lost
    for (int frame = 30; frame < 30 + Anchoring::kBlendFrames; ++frame) {
        EXPECT_GT(gap[frame], frame == 30 ? gap[29] : gap[frame - 1]) << frame;
        EXPECT_LT(gap[frame] - gap[frame - 1], 1.5f * 0.1f / Anchoring::kBlendFrames + 1e-4f);
    }
    EXPECT_NEAR(gap[59], 0.1f, 1e-4f);
    EXPECT_FLOAT_EQ(anchoring.weight(TrackerRole::Head), 1.0f);
}

TEST(Anchoring, TheAnimatorAnchorsUnlessSwitchedOff)
{
    Animator animator(relia::testing::random_weights(*find_config("tiny"), 2));
    Animator bare = animator;
    bare.set_corrections(false);
    std::mt19937 rng(9);
    const Skeleton skeleton;
    double bare_error = 0;
    for (int frame = 0; frame < 30; ++frame) {
        LocalPose pose = random_pose(rng);
        const TrackerInput in = trackers_of(skeleton.forward(pose));
        const BodyPose& anchored = animator.step(in);
        EXPECT_LT((anchored.positions[joints::kHead] - in.poses[kHeadRole].position).norm(), 1e-3f);
        bare_error += (bare.step(in).positions[joints::kHead] - in.poses[kHeadRole].position).norm();
    }
    EXPECT_GT(bare_error / 30, 0.01);  // a random network's head is elsewhere
}

TEST(TransitionBlend, AReturnAfterALossEasesIntoTheNetworksPoseWithoutAJump)
{
    std::mt19937 rng(13);
    const BodyPose before = body(random_pose(rng));  // the network while the trackers were lost
    const BodyPose after = body(random_pose(rng));   // and once they are back: far from it
    constexpr std::uint8_t kAll = 0b111;
    TransitionBlend blend;
    const auto step = [&](const BodyPose& network, std::uint8_t usable) {
        BodyPose pose = network;
        blend.apply(usable, pose);
        return pose;
    };
    step(before, kAll);
    for (int frame = 0; frame < TransitionBlend::kMinLostFrames; ++frame) {
        step(before, 0);
        EXPECT_FALSE(blend.blending());
    }
    std::vector<float> distance;  // of the published pelvis and left wrist from the network's
    BodyPose published = before;
    for (int frame = 0; frame < TransitionBlend::kBlendFrames + 3; ++frame) {
        const BodyPose next = step(after, kAll);
        EXPECT_TRUE(next.positions[20].allFinite());
        // The network jumped the whole way at once; the published wrist moves
        // at most a third of it in any frame (eased: about a fifth).
        const float jump = (after.positions[20] - before.positions[20]).norm();
        EXPECT_LT((next.positions[20] - published.positions[20]).norm(), jump / 3.0f) << frame;
        distance.push_back((next.positions[20] - after.positions[20]).norm());
        published = next;
    }
    ASSERT_GT((after.positions[20] - before.positions[20]).norm(), 0.3f);                // a real jump
    EXPECT_GT(distance[0], 0.9f * (after.positions[20] - before.positions[20]).norm());  // not taken at once
    for (int frame = 1; frame < TransitionBlend::kBlendFrames; ++frame) EXPECT_LT(distance[frame], distance[frame - 1]);
    EXPECT_LT(distance[TransitionBlend::kBlendFrames - 1], 1e-5f);  // there at the end, and it stays
    EXPECT_LT(distance.back(), 1e-5f);
    EXPECT_FALSE(blend.blending());

    // A drop-out shorter than kMinLostFrames starts no fade: the network's pose is published as it is.
    for (int frame = 0; frame < TransitionBlend::kMinLostFrames - 1; ++frame) step(after, 0);
    EXPECT_LT((step(before, kAll).positions[20] - before.positions[20]).norm(), 1e-6f);
    EXPECT_FALSE(blend.blending());
}
