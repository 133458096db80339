// SPDX-License-Identifier: Apache-2.0
// The procedural (VRIK-style) body: the head joint on its tracker, the hands
// reached, the feet planted until the body moves or turns past a threshold,
// then stepping one at a time, the knees bending for a crouch.
#include "relia/model/procedural_body.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace relia;
using namespace relia::model;

namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// A person standing, arms down, facing `yaw` at `at` (the pelvis), as trackers see them.
TrackerInput standing_trackers(float yaw, const Eigen::Vector3f& at, float crouch = 0.0f)
{
    const Skeleton skeleton;
    LocalPose pose = LocalPose::rest(at + Eigen::Vector3f(0, skeleton.rest_pelvis_height() - crouch, 0));
    pose.rotations[joints::kPelvis] = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY());
    pose.rotations[joints::kLeftShoulder] = Eigen::AngleAxisf(-1.2f, Eigen::Vector3f::UnitZ());
    pose.rotations[joints::kRightShoulder] = Eigen::AngleAxisf(1.2f, Eigen::Vector3f::UnitZ());
    pose.rotations[joints::kLeftElbow] = Eigen::AngleAxisf(-0.6f, Eigen::Vector3f::UnitY());
    pose.rotations[joints::kRightElbow] = Eigen::AngleAxisf(0.6f, Eigen::Vector3f::UnitY());
    const GlobalPose body = skeleton.forward(pose);
    TrackerInput input;
    for (int r = 0; r < 3; ++r) input.poses[r] = body.joint(kTrackerJoint[r]);
    input.valid_mask = kHeadAndHands;
    return input;
}

float horizontal(const Eigen::Vector3f& v) { return Eigen::Vector2f(v.x(), v.z()).norm(); }

float knee_bend(const BodyPose& pose, int hip, int knee, int ankle)
{
    const Eigen::Vector3f thigh = pose.positions[knee] - pose.positions[hip],
                          shin = pose.positions[ankle] - pose.positions[knee];
    return std::atan2(thigh.cross(shin).norm(), thigh.dot(shin)) * 180.0f / kPi;
}

}  // namespace

TEST(ProceduralBody, TheHeadAndHandsAreOnTheirTrackersAndTheFeetOnTheFloor)
{
    ProceduralBody body;
    const TrackerInput input = standing_trackers(0.7f, Eigen::Vector3f(1.0f, 0.0f, -0.5f));
    const BodyPose* pose = nullptr;
    for (int frame = 0; frame < 30; ++frame) pose = &body.step(input);
    ASSERT_TRUE(pose->finite());
    EXPECT_FALSE(pose->predicted);
    EXPECT_LT((pose->positions[joints::kHead] - input.poses[0].position).norm(), 1e-4f);
    EXPECT_LT(pose->global_rotations[joints::kHead].angularDistance(input.poses[0].orientation), 1e-3f);
    for (int r = 1; r < 3; ++r) {
        EXPECT_LT((pose->positions[kTrackerJoint[r]] - input.poses[r].position).norm(), 2e-3f) << r;
        EXPECT_LT(pose->global_rotations[kTrackerJoint[r]].angularDistance(input.poses[r].orientation), 1e-3f) << r;
    }
    // Standing: the feet under the hips, flat on the floor, the body facing the head's way.
    const float ankle_height = Skeleton().rest_pelvis_height() + Skeleton().rest_joints()[joints::kLeftAnkle].y();
    for (int ankle : {joints::kLeftAnkle, joints::kRightAnkle}) {
        EXPECT_NEAR(pose->positions[ankle].y(), ankle_height, 2e-3f);
        EXPECT_LT(horizontal(pose->positions[ankle] - pose->root_translation), 0.15f);
    }
    const Eigen::Vector3f facing = pose->global_rotations[joints::kPelvis] * Eigen::Vector3f::UnitZ();
    EXPECT_NEAR(std::atan2(facing.x(), facing.z()), 0.7f, 0.05f);
}

TEST(ProceduralBody, FeetStayPlantedWhileTheBodySwaysAndStepWhenItWalks)
{
    ProceduralBody body;
    // Swaying 5 cm about a spot: no step, and the planted feet do not move at all.
    Eigen::Vector3f left_plant;
    for (int frame = 0; frame < 120; ++frame) {
        const float sway = 0.05f * std::sin(frame * 0.1f);
        const BodyPose& pose = body.step(standing_trackers(0.0f, Eigen::Vector3f(sway, 0, 0)));
        if (frame == 0) left_plant = pose.positions[joints::kLeftAnkle];
        EXPECT_LT((pose.positions[joints::kLeftAnkle] - left_plant).norm(), 1e-4f) << frame;
    }
    // Walking along +z at 1 m/s for 3 s: the feet step, one at a time, and keep up.
    int steps = 0;
    int last_moving = -1;  // the foot in the air last frame
    Eigen::Vector3f previous[2];
    for (int frame = 0; frame < 180; ++frame) {
        const BodyPose& pose = body.step(standing_trackers(0.0f, Eigen::Vector3f(0, 0, frame / 60.0f)));
        std::array<bool, 2> moving{};
        for (int side = 0; side < 2; ++side) {
            const int ankle = side == 0 ? joints::kLeftAnkle : joints::kRightAnkle;
            // A planted ankle stays within IK's fraction of a millimetre; a stepping one moves centimetres.
            if (frame > 0) moving[side] = (pose.positions[ankle] - previous[side]).norm() > 1e-3f;
            previous[side] = pose.positions[ankle];
            EXPECT_LT(std::abs(pose.positions[ankle].z() - pose.root_translation.z()), 0.45f) << frame;
        }
        EXPECT_FALSE(moving[0] && moving[1]) << "both feet in the air at frame " << frame;
        const int in_air = moving[0] ? 0 : moving[1] ? 1 : -1;
        steps += in_air >= 0 && in_air != last_moving;
        if (in_air >= 0) last_moving = in_air;
    }
    EXPECT_GE(steps, 5);  // 3 m at about a step per 0.4-0.6 m
    EXPECT_LE(steps, 12);
}

TEST(ProceduralBody, ATurnInPlaceStepsBothFeetAroundAndACrouchBendsTheKnees)
{
    ProceduralBody body;
    for (int frame = 0; frame < 30; ++frame) body.step(standing_trackers(0.0f, Eigen::Vector3f::Zero()));
    // A quarter turn in half a second, then standing.
    for (int frame = 0; frame <= 90; ++frame)
        body.step(standing_trackers(std::min(frame / 30.0f, 1.0f) * kPi / 2, Eigen::Vector3f::Zero()));
    const BodyPose& turned = body.step(standing_trackers(kPi / 2, Eigen::Vector3f::Zero()));
    const Skeleton skeleton;
    for (int foot : {joints::kLeftFoot, joints::kRightFoot}) {
        const int ankle = foot == joints::kLeftFoot ? joints::kLeftAnkle : joints::kRightAnkle;
        const Eigen::Vector3f toes = turned.positions[foot] - turned.positions[ankle];
        const Eigen::Vector3f rest = skeleton.rest_joints()[foot] - skeleton.rest_joints()[ankle];  // splayed
        EXPECT_NEAR(std::atan2(toes.x(), toes.z()), std::atan2(rest.x(), rest.z()) + kPi / 2, 0.02f)
            << "a foot left pointing the old way";
        EXPECT_NEAR(toes.y(), rest.y(), 1e-3f) << "not flat";
    }
    const float straight = knee_bend(turned, joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle);
    // Crouching 25 cm: the head comes down, the feet stay, the knees bend.
    const Eigen::Vector3f ankle_before = turned.positions[joints::kLeftAnkle];
    const BodyPose* crouched = nullptr;
    for (int frame = 0; frame < 30; ++frame)
        crouched = &body.step(standing_trackers(kPi / 2, Eigen::Vector3f::Zero(), 0.25f * frame / 29.0f));
    EXPECT_LT((crouched->positions[joints::kLeftAnkle] - ankle_before).norm(), 1e-3f);
    EXPECT_GT(knee_bend(*crouched, joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle), straight + 30.0f);
    EXPECT_TRUE(crouched->finite());
}

TEST(ProceduralBody, ALostHeadHoldsTheBodyAndALostHandStaysWhereItWasLastSeen)
{
    ProceduralBody body;
    TrackerInput input = standing_trackers(0.0f, Eigen::Vector3f::Zero());
    const BodyPose held = body.step(input);
    input.valid_mask = 0;
    input.poses[0].position.x() += 1.0f;
    const BodyPose& lost = body.step(input);
    EXPECT_TRUE(lost.predicted);
    EXPECT_EQ(lost.positions[joints::kHead], held.positions[joints::kHead]);
    // The left hand lost while the head moves 10 cm: the wrist stays at its last tracker pose.
    input = standing_trackers(0.0f, Eigen::Vector3f(0.1f, 0, 0));
    input.valid_mask = kHeadAndHands & ~role_bit(TrackerRole::LeftHand);
    const BodyPose& one_hand = body.step(input);
    EXPECT_FALSE(one_hand.predicted);
    EXPECT_LT((one_hand.positions[joints::kLeftWrist] - held.positions[joints::kLeftWrist]).norm(), 2e-3f);
}
