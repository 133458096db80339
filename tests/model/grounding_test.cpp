// SPDX-License-Identifier: Apache-2.0
#include "relia/model/grounding.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/weights.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace relia;
using namespace relia::model;

namespace {

using Side = Grounding::Side;
constexpr std::array<int, 4> kFloorJoints = {joints::kLeftAnkle, joints::kRightAnkle, joints::kLeftFoot,
                                             joints::kRightFoot};

// A relaxed stance: arms down, knees bent 15 degrees, feet flat with their
// soles on the floor; then moved by `offset`.
LocalPose standing(const Eigen::Vector3f& offset = Eigen::Vector3f::Zero())
{
    constexpr float kKneeBend = 0.26f;  // radians
    const Skeleton skeleton;
    LocalPose pose = LocalPose::rest();
    pose.rotations[joints::kLeftShoulder] = Eigen::AngleAxisf(-1.2f, Eigen::Vector3f::UnitZ());
    pose.rotations[joints::kRightShoulder] = Eigen::AngleAxisf(1.2f, Eigen::Vector3f::UnitZ());
    for (const auto [hip, knee, ankle] : {std::array{joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle},
                                          std::array{joints::kRightHip, joints::kRightKnee, joints::kRightAnkle}}) {
        pose.rotations[hip] = Eigen::AngleAxisf(-0.5f * kKneeBend, Eigen::Vector3f::UnitX());
        pose.rotations[knee] = Eigen::AngleAxisf(kKneeBend, Eigen::Vector3f::UnitX());
        pose.rotations[ankle] = Eigen::AngleAxisf(-0.5f * kKneeBend, Eigen::Vector3f::UnitX());
    }
    const float ball = skeleton.forward(pose).positions[joints::kLeftFoot].y();
    pose.root_position.y() =
        skeleton.rest_pelvis_height() - (ball - skeleton.forward(LocalPose::rest()).positions[joints::kLeftFoot].y());
    pose.root_position += offset;
    return pose;
}

float lowest_floor_joint(const BodyPose& pose)
{
    float lowest = 1e9f;
    for (int j : kFloorJoints) lowest = std::min(lowest, pose.positions[j].y());
    return lowest;
}

// The knee's bend: 0 for a straight leg, degrees.
float knee_bend(const BodyPose& pose, int hip, int knee, int ankle)
{
    const Eigen::Vector3f thigh = pose.positions[knee] - pose.positions[hip],
                          shin = pose.positions[ankle] - pose.positions[knee];
    return std::atan2(thigh.cross(shin).norm(), thigh.dot(shin)) * 57.29578f;
}

float horizontal(const Eigen::Vector3f& v) { return Eigen::Vector2f(v.x(), v.z()).norm(); }

}  // namespace

TEST(Grounding, AFootBelowTheFloorIsRaisedByBendingTheKnee)
{
    // The network's body 20 cm too low for its straight legs: the feet rise
    // onto the floor, the knees bend, and the pelvis and the upper body stay.
    const BodyPose network = BodyPose::from_local(standing(Eigen::Vector3f(0.3f, -0.2f, -0.5f)));
    ASSERT_LT(lowest_floor_joint(network), -0.15f);
    Grounding grounding;
    BodyPose pose = network;
    grounding.apply(pose);
    EXPECT_GE(pose.positions[joints::kLeftFoot].y(), Grounding::kToeClearance - 1e-3f);
    EXPECT_GE(pose.positions[joints::kLeftAnkle].y(), Grounding::kAnkleClearance - 1e-3f);
    EXPECT_GE(lowest_floor_joint(pose), Grounding::kToeClearance - 1e-3f);
    for (int j : {joints::kPelvis, joints::kSpine3, joints::kHead, joints::kLeftWrist, joints::kRightWrist})
        EXPECT_LT((pose.positions[j] - network.positions[j]).norm(), 1e-5f) << kJointNames[j];
    EXPECT_GT(knee_bend(pose, joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle), 30.0f);
    EXPECT_GT(knee_bend(pose, joints::kRightHip, joints::kRightKnee, joints::kRightAnkle), 30.0f);
    // In the hinge's way: the knees go forward (+z), not back or sideways.
    for (int knee : {joints::kLeftKnee, joints::kRightKnee}) {
        EXPECT_GT(pose.positions[knee].z() - network.positions[knee].z(), 0.05f);
        EXPECT_LT(std::abs(pose.positions[knee].x() - network.positions[knee].x()), 0.01f);
    }
    // The feet stay under the body, turned as the network turned them.
    for (int ball : {joints::kLeftFoot, joints::kRightFoot})
        EXPECT_LT(horizontal(pose.positions[ball] - network.positions[ball]), 1e-3f);
    EXPECT_LT(pose.global_rotations[joints::kLeftAnkle].angularDistance(network.global_rotations[joints::kLeftAnkle]),
              1e-3f);
    // The pose is its own forward kinematics: every bone keeps its length.
    const BodyPose again = BodyPose::from_local({pose.local_rotations, pose.root_translation});
    for (int j = 0; j < kJointCount; ++j) EXPECT_LT((again.positions[j] - pose.positions[j]).norm(), 1e-5f);
}

TEST(Grounding, AStandingBodyIsLeftAsItIs)
{
    const BodyPose network = BodyPose::from_local(standing(Eigen::Vector3f(1.0f, 0.0f, 2.0f)));
    Grounding grounding;
    for (int frame = 0; frame < 30; ++frame) {
        BodyPose pose = network;
        grounding.apply(pose);
        for (int j = 0; j < kJointCount; ++j)
            ASSERT_LT((pose.positions[j] - network.positions[j]).norm(), 1e-5f) << kJointNames[j] << ", " << frame;
    }
    EXPECT_TRUE(grounding.planted(Side::Left));
    EXPECT_TRUE(grounding.planted(Side::Right));
}

TEST(Grounding, APlantedFootStandsStillWhileTheNetworksWanders)
{
    // The network's whole body trembles by up to 2 mm a frame (7 cm/s on
    // average, under the contact speed) around one place for 2 s; the
    // planted feet stand on the mean of it and move a fraction as much.
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-0.002f, 0.002f);
    Grounding grounding;
    double network_path = 0, planted_path = 0;
    Eigen::Vector3f last_network = Eigen::Vector3f::Zero(), last_planted = Eigen::Vector3f::Zero();
    for (int frame = 0; frame < 120; ++frame) {
        BodyPose pose = BodyPose::from_local(standing(Eigen::Vector3f(u(rng), 0.0f, u(rng))));
        const Eigen::Vector3f network_ball = pose.positions[joints::kLeftFoot];
        grounding.apply(pose);
        if (frame > 0) {
            ASSERT_TRUE(grounding.planted(Side::Left)) << frame;  // the first frame has no speed yet
        }
        if (frame > 0) {
            network_path += horizontal(network_ball - last_network);
            planted_path += horizontal(pose.positions[joints::kLeftFoot] - last_planted);
        }
        last_network = network_ball;
        last_planted = pose.positions[joints::kLeftFoot];
    }
    EXPECT_LT(planted_path, 0.1 * network_path) << planted_path << " m against the network's " << network_path;
}

TEST(Grounding, AFootThatLiftsFadesBackToTheNetworksWithoutAJump)
{
    // Planted while the network's foot slides 5 cm (over 0.5 s), then the
    // network steps: the left foot rises 15 cm over 0.25 s while moving on.
    Grounding grounding;
    LocalPose local = standing();
    Eigen::Vector3f previous_ball = Eigen::Vector3f::Zero();
    float largest_step = 0, network_largest_step = 0;
    Eigen::Vector3f network_previous = Eigen::Vector3f::Zero();
    int lifted_at = -1;
    for (int frame = 0; frame < 90; ++frame) {
        // The step: the left leg's hip flexes and knee bends, the ball rises.
        const float t = std::clamp(static_cast<float>(frame - 30) / 15.0f, 0.0f, 1.0f);
        LocalPose stepping = local;
        stepping.rotations[joints::kLeftHip] *=
            Eigen::Quaternionf(Eigen::AngleAxisf(-0.6f * t, Eigen::Vector3f::UnitX()));
        stepping.rotations[joints::kLeftKnee] *=
            Eigen::Quaternionf(Eigen::AngleAxisf(0.6f * t, Eigen::Vector3f::UnitX()));
        BodyPose pose = BodyPose::from_local(stepping);
        if (frame < 30) local.root_position.z() += 0.05f / 30;
        const Eigen::Vector3f network_ball = pose.positions[joints::kLeftFoot];
        grounding.apply(pose);
        const Eigen::Vector3f ball = pose.positions[joints::kLeftFoot];
        if (frame == 1) {
            ASSERT_TRUE(grounding.planted(Side::Left));
        }
        if (frame > 1 && lifted_at < 0 && !grounding.planted(Side::Left)) lifted_at = frame;
        // What readers get (BodyPose::planted_feet, published in the frame's flags) is the contact itself.
        ASSERT_EQ((pose.planted_feet & kLeftFootPlanted) != 0, grounding.planted(Side::Left)) << frame;
        ASSERT_EQ((pose.planted_feet & kRightFootPlanted) != 0, grounding.planted(Side::Right)) << frame;
        if (frame > 0) {
            largest_step = std::max(largest_step, (ball - previous_ball).norm());
            network_largest_step = std::max(network_largest_step, (network_ball - network_previous).norm());
        }
        previous_ball = ball;
        network_previous = network_ball;
        if (frame == 89) {
            EXPECT_LT((ball - network_ball).norm(), 1e-4f);  // the fade is over
        }
    }
    ASSERT_GT(lifted_at, 30);
    EXPECT_LT(lifted_at, 45);
    // No frame moves the foot more than the network's own fastest frame and what the fade adds to it.
    EXPECT_LT(largest_step, network_largest_step + 0.01f) << largest_step << " m against " << network_largest_step;
}

TEST(Grounding, ContactHasHysteresis)
{
    // A foot hovering about the contact height (4.5 / 5.5 cm above its
    // standing height, every other frame) plants once and stays planted; it
    // lifts only above kLiftHeight.
    Grounding grounding;
    int changes = 0;
    bool was_planted = false;
    for (int frame = 0; frame < 60; ++frame) {
        LocalPose local = standing(Eigen::Vector3f(0.0f, frame % 2 ? 0.025f : 0.015f, 0.0f));
        BodyPose pose = BodyPose::from_local(local);
        grounding.apply(pose);
        changes += grounding.planted(Side::Left) != was_planted;
        was_planted = grounding.planted(Side::Left);
    }
    EXPECT_EQ(changes, 1);
    EXPECT_TRUE(was_planted);
    BodyPose high = BodyPose::from_local(standing(Eigen::Vector3f(0.0f, Grounding::kLiftHeight, 0.0f)));
    grounding.apply(high);
    EXPECT_FALSE(grounding.planted(Side::Left));
}

TEST(Grounding, TheFloorIsWhereItIsSetAndResetForgetsThePlantedFeet)
{
    Grounding grounding;
    grounding.set_floor(0.3f);
    BodyPose pose = BodyPose::from_local(standing());
    grounding.apply(pose);
    pose = BodyPose::from_local(standing());
    grounding.apply(pose);
    EXPECT_GE(lowest_floor_joint(pose), 0.3f + Grounding::kToeClearance - 1e-3f);
    EXPECT_TRUE(grounding.planted(Side::Left));
    grounding.reset();
    EXPECT_FALSE(grounding.planted(Side::Left));
    EXPECT_FLOAT_EQ(grounding.floor(), 0.3f);
}

// The shipped model on a synthetic crouch: standing, then over 1 s down until
// the head is 40 cm lower (hips, knees and ankles flexed, the soles on the
// floor), held 1 s, and up again. With the grounding no foot joint goes under
// the floor and the knees bend; the network alone keeps its legs straighter.
TEST(Grounding, TheShippedModelCrouchesWithTheFeetOnTheFloor)
{
    auto animator = Animator::load(default_weights_path());
    ASSERT_TRUE(animator.ok()) << animator.error().message;
    Animator ungrounded = *animator;
    ungrounded.set_grounding(false);
    const Skeleton skeleton;
    const GlobalPose upright = skeleton.forward(standing());
    const float standing_head = upright.positions[joints::kHead].y(),
                standing_ball = upright.positions[joints::kLeftFoot].y();
    float deepest_head_drop = 0, lowest = 1e9f, lowest_ungrounded = 1e9f, least_deep_bend = 180;
    for (int frame = 0; frame < 300; ++frame) {
        const float s = frame / 60.0f;
        const float depth = s < 1 ? 0 : s < 2 ? (s - 1) : s < 3 ? 1 : s < 4 ? 4 - s : 0;  // 0..1
        const float bend = 1.6f * (0.5f - 0.5f * std::cos(3.14159265f * depth));          // radians at the knee
        LocalPose truth = standing();
        for (int hip : {joints::kLeftHip, joints::kRightHip})
            truth.rotations[hip] = Eigen::AngleAxisf(-0.75f * bend, Eigen::Vector3f::UnitX());
        for (int knee : {joints::kLeftKnee, joints::kRightKnee})
            truth.rotations[knee] = Eigen::AngleAxisf(bend, Eigen::Vector3f::UnitX());
        for (int ankle : {joints::kLeftAnkle, joints::kRightAnkle})
            truth.rotations[ankle] = Eigen::AngleAxisf(-0.25f * bend, Eigen::Vector3f::UnitX());
        truth.rotations[joints::kSpine1] = Eigen::AngleAxisf(0.5f * bend, Eigen::Vector3f::UnitX());  // lean on
        // The soles stay on the floor: the pelvis comes down by what the legs lost.
        GlobalPose g = skeleton.forward(truth);
        truth.root_position.y() -= g.positions[joints::kLeftFoot].y() - standing_ball;
        skeleton.forward(truth, g);
        TrackerInput in;
        for (int r = 0; r < 3; ++r) {
            in.poses[r] = g.joint(kTrackerJoint[r]);
            in.valid_mask |= role_bit(r);
        }
        const float head_drop = standing_head - g.positions[joints::kHead].y();
        deepest_head_drop = std::max(deepest_head_drop, head_drop);
        const BodyPose& pose = animator->step(in);
        lowest = std::min(lowest, lowest_floor_joint(pose));
        lowest_ungrounded = std::min(lowest_ungrounded, lowest_floor_joint(ungrounded.step(in)));
        if (head_drop > 0.35f)
            for (auto [hip, knee, ankle] : {std::array{joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle},
                                            std::array{joints::kRightHip, joints::kRightKnee, joints::kRightAnkle}})
                least_deep_bend = std::min(least_deep_bend, knee_bend(pose, hip, knee, ankle));
    }
    ASSERT_GT(deepest_head_drop, 0.4f);
    EXPECT_GT(lowest, -0.005f) << "the ungrounded network's lowest: " << lowest_ungrounded;
    EXPECT_GT(least_deep_bend, 45.0f);
    RecordProperty("lowest_ungrounded_cm", std::to_string(100 * lowest_ungrounded));
    std::printf("crouch: lowest foot joint %.1f cm (ungrounded %.1f cm), least knee bend below -35 cm %.0f deg\n",
                100 * lowest, 100 * lowest_ungrounded, least_deep_bend);
}

TEST(Grounding, FeetLiftedForAReturnFollowTheBodyWithoutAJump)
{
    // Planted, then lifted as the animator lifts them when the head tracker
    // comes back; the body then moves 10 cm in 0.2 s (0.5 m/s, too fast to
    // plant) and the feet follow it, never faster than it plus the fade.
    Grounding grounding;
    for (int frame = 0; frame < 10; ++frame) {
        BodyPose pose = BodyPose::from_local(standing());
        grounding.apply(pose);
    }
    ASSERT_TRUE(grounding.planted(Side::Left));
    BodyPose pose = BodyPose::from_local(standing());
    grounding.lift_feet(pose);
    EXPECT_FALSE(grounding.planted(Side::Left));
    EXPECT_FALSE(grounding.planted(Side::Right));
    Eigen::Vector3f previous = pose.positions[joints::kLeftFoot];
    for (int frame = 1; frame <= 24; ++frame) {
        const float moved = 0.1f * std::min(frame, 12) / 12.0f;
        pose = BodyPose::from_local(standing(Eigen::Vector3f(0.0f, 0.0f, moved)));
        const Eigen::Vector3f network_ball = pose.positions[joints::kLeftFoot];
        grounding.apply(pose);
        const Eigen::Vector3f ball = pose.positions[joints::kLeftFoot];
        EXPECT_LT((ball - previous).norm(), 0.1f / 12 + 0.005f) << frame;
        if (frame <= 12) {
            EXPECT_FALSE(grounding.planted(Side::Left)) << frame;
        }
        if (frame == 24) {
            EXPECT_LT((ball - network_ball).norm(), 1e-4f);
        }
        previous = ball;
    }
}

TEST(Grounding, NoFootPlantsWhileTheCallerSaysNotNow)
{
    Grounding grounding;
    for (int frame = 0; frame < 12; ++frame) {
        BodyPose pose = BodyPose::from_local(standing());
        grounding.apply(pose, false);
        EXPECT_FALSE(grounding.planted(Side::Left)) << frame;
    }
    BodyPose pose = BodyPose::from_local(standing());
    grounding.apply(pose);
    EXPECT_TRUE(grounding.planted(Side::Left));
}

TEST(Grounding, LearnedContactDecidesInsteadOfTheNetworksFoot)
{
    // The network's feet slide at 0.45 m/s, faster than kLiftSpeed, so its
    // own feet would never count as standing; with the learned probability
    // high the left foot plants and stands on the floor anyway, while the
    // right, its probability low, follows the network.
    Grounding grounding;
    const auto step = [&](int frame, float left, float right) {
        BodyPose pose = BodyPose::from_local(standing(Eigen::Vector3f(0.0f, 0.0f, 0.0075f * frame)));
        pose.contact_learned = true;
        pose.contact_probability = {left, right};
        const Eigen::Vector3f network_right = pose.positions[joints::kRightFoot];
        grounding.apply(pose);
        return std::pair{pose, network_right};
    };
    Eigen::Vector3f planted_at = Eigen::Vector3f::Zero();
    for (int frame = 0; frame < 12; ++frame) {
        const auto [pose, network_right] = step(frame, 0.95f, 0.05f);
        ASSERT_TRUE(grounding.planted(Side::Left)) << frame;
        ASSERT_FALSE(grounding.planted(Side::Right)) << frame;
        EXPECT_EQ(pose.planted_feet, kLeftFootPlanted);
        EXPECT_LT((pose.positions[joints::kRightFoot] - network_right).norm(), 1e-4f);
        if (frame == 0) planted_at = pose.positions[joints::kLeftFoot];
        // The planted spot is the mean of the network's balls so far: it moves at most half as fast as they do.
        EXPECT_LT(horizontal(pose.positions[joints::kLeftFoot] - planted_at), 0.5f * 0.0075f * frame + 1e-4f);
    }
    // Hysteresis: a probability between the two thresholds keeps the state it finds.
    constexpr float kBetween[2] = {Grounding::kLiftProbability + 0.01f, Grounding::kPlantProbability - 0.01f};
    for (int frame = 12; frame < 20; ++frame) {
        step(frame, kBetween[frame % 2], kBetween[frame % 2]);
        ASSERT_TRUE(grounding.planted(Side::Left)) << frame;
        ASSERT_FALSE(grounding.planted(Side::Right)) << frame;
    }
    step(20, Grounding::kLiftProbability - 0.01f, Grounding::kPlantProbability + 0.01f);
    EXPECT_FALSE(grounding.planted(Side::Left));
    EXPECT_TRUE(grounding.planted(Side::Right));
    // A middling probability plants a foot that is also low and slow (a user standing still), not a sliding one.
    constexpr float kMiddling = 0.5f * (Grounding::kLiftProbability + Grounding::kPlantProbability);
    Grounding still, sliding;
    for (int frame = 0; frame < 6; ++frame) {
        for (Grounding* g : {&still, &sliding}) {
            BodyPose pose = BodyPose::from_local(
                standing(Eigen::Vector3f(0.0f, 0.0f, g == &sliding ? 0.0075f * static_cast<float>(frame) : 0.0f)));
            pose.contact_learned = true;
            pose.contact_probability = {kMiddling, kMiddling};
            g->apply(pose);
        }
        if (frame > 0) {  // the first frame has no speed yet
            EXPECT_TRUE(still.planted(Side::Left)) << frame;
            EXPECT_FALSE(sliding.planted(Side::Left)) << frame;
        }
    }
    // Without the learned probability the same sliding feet do not plant: the thresholds decide.
    Grounding thresholds;
    for (int frame = 0; frame < 12; ++frame) {
        BodyPose pose = BodyPose::from_local(standing(Eigen::Vector3f(0.0f, 0.0f, 0.0075f * frame)));
        thresholds.apply(pose);
        if (frame > 0) {
            EXPECT_FALSE(thresholds.planted(Side::Left)) << frame;
        }
    }
}
