// SPDX-License-Identifier: Apache-2.0
// The stand-still calibration: a user of any height, facing any way, whose
// headset is read half a turn wrong and whose controllers are held askew,
// comes out with the right height and every joint as the body has it; a
// capture it cannot trust is refused with the reason.
#include "relia/model/calibration.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <vector>

namespace relia::model {
namespace {

using std::numbers::pi_v;
constexpr int kSteps = 180;  // 3 s at 60 Hz

Eigen::Quaternionf turn(float degrees, const Eigen::Vector3f& axis)
{
    return Eigen::Quaternionf(Eigen::AngleAxisf(degrees * pi_v<float> / 180.0f, axis.normalized()));
}

// A user standing straight, arms down at the sides, facing `yaw` (about +y
// from SMPL's +z), at `height`, on a floor at `floor`; the head and wrists
// turned as people stand so (model::standing_joints).
GlobalPose standing(float height, float yaw, float floor)
{
    const Skeleton skeleton = Skeleton::for_height(height);
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.4f, floor + skeleton.rest_pelvis_height(), -0.3f));
    pose.rotations[joints::kPelvis] = turn(yaw, Eigen::Vector3f::UnitY());
    pose.rotations[joints::kLeftShoulder] = turn(-90.0f, Eigen::Vector3f::UnitZ());
    pose.rotations[joints::kRightShoulder] = turn(90.0f, Eigen::Vector3f::UnitZ());
    GlobalPose body = skeleton.forward(pose);
    const auto joints = standing_joints(yaw * pi_v<float> / 180.0f);
    for (int r = 0; r < 3; ++r) body.rotations[kTrackerJoint[r]] = joints[r];
    return body;
}

// What the devices report for those joints when each is worn with `mounts`
// (joint = device x mount), with a person's sway and the trackers' noise.
std::vector<std::array<TrackerSample, kTrackerRoleCount>> capture(
    const GlobalPose& body, const std::array<RigidPose, kTrackerRoleCount>& mounts, unsigned seed = 1)
{
    std::mt19937 random(seed);
    std::normal_distribution<float> noise(0.0f, 1.0f);
    std::vector<std::array<TrackerSample, kTrackerRoleCount>> steps(kSteps);
    for (int s = 0; s < kSteps; ++s)
        for (int r = 0; r < 3; ++r) {
            RigidPose joint = body.joint(kTrackerJoint[r]);
            const float sway = 0.01f * std::sin(2.0f * pi_v<float> * s / kSteps);  // 1 cm
            joint.position += Eigen::Vector3f(sway + 0.002f * noise(random), 0.002f * noise(random), 0.0f);
            joint.orientation =
                joint.orientation * turn(1.0f, Eigen::Vector3f(noise(random), noise(random), noise(random)));
            TrackerSample& sample = steps[s][r];
            sample.flags = kTrackerValid;
            sample.pose.orientation = (joint.orientation * mounts[r].orientation.conjugate()).normalized();
            sample.pose.position = joint.position - sample.pose.orientation * mounts[r].position;
        }
    return steps;
}

InputCalibration head_and_hands()
{
    InputCalibration input;
    input.configured_mask = kHeadAndHands;
    return input;
}

std::array<RigidPose, kTrackerRoleCount> askew_mounts()
{
    std::array<RigidPose, kTrackerRoleCount> mounts{};
    mounts[0].orientation = turn(180.0f, Eigen::Vector3f::UnitY());           // the headset read half a turn wrong
    mounts[1].orientation = turn(18.0f, Eigen::Vector3f(1.0f, 0.3f, -0.2f));  // controllers held askew
    mounts[2].orientation = turn(-14.0f, Eigen::Vector3f(0.2f, 1.0f, 0.5f));
    return mounts;
}

TEST(Calibration, AnyUserFacingAnyWayGetsTheirHeightAndJointsBack)
{
    for (const float height : {1.52f, 1.80f, 2.0f})
        for (const float yaw : {0.0f, 90.0f, 180.0f, -135.0f}) {
            SCOPED_TRACE(testing::Message() << height << " m, facing " << yaw << " deg");
            const GlobalPose body = standing(height, yaw, 0.0f);
            const auto steps = capture(body, askew_mounts());
            const Result<Calibration> calibration = calibrate(steps, head_and_hands(), {});
            ASSERT_TRUE(calibration) << calibration.error().message;
            EXPECT_NEAR(calibration->height, height, 0.02f);
            EXPECT_EQ(calibration->measured_mask, kHeadAndHands);
            // Calibrated, the input stage puts every tracker's joint as the body has it (to the noise).
            InputCalibration input = head_and_hands();
            calibration->apply_to(input);
            TrackerInput placed_input;
            PlacedTrackers placed;
            InputStage(input).apply(steps[kSteps / 2], placed_input, placed);
            for (int r = 0; r < 3; ++r)
                EXPECT_LT(placed.joints[r].orientation.angularDistance(body.rotations[kTrackerJoint[r]]),
                          5.0f * pi_v<float> / 180.0f)
                    << kTrackerRoleNames[r];
        }
}

TEST(Calibration, AGivenHeightMeasuresTheFloor)
{
    const GlobalPose body = standing(1.70f, 30.0f, 0.85f);  // e.g. an OpenXR local space, the floor unknown
    const Result<Calibration> calibration = calibrate(capture(body, askew_mounts()), head_and_hands(), {1.70f, 0.0f});
    ASSERT_TRUE(calibration) << calibration.error().message;
    EXPECT_NEAR(calibration->floor_height, 0.85f, 0.02f);
    EXPECT_FLOAT_EQ(calibration->height, 1.70f);
    // Without the height, the same capture over the floor at 0 would be a 2.5 m person: refused.
    const Result<Calibration> guessed = calibrate(capture(body, askew_mounts()), head_and_hands(), {});
    ASSERT_FALSE(guessed);
    EXPECT_NE(guessed.error().message.find("not plausible"), std::string::npos) << guessed.error().message;
    EXPECT_NE(guessed.error().message.find("Give the height instead"), std::string::npos);
    // A height given out of range says so as it is (999 mm read "1.00 m"), and not to give the height.
    const Result<Calibration> short_of = calibrate(capture(body, askew_mounts()), head_and_hands(), {0.999f, 0.0f});
    ASSERT_FALSE(short_of);
    EXPECT_EQ(short_of.error().message, "a height of 0.999 m is not plausible (1.0-2.3 m): give yours in metres");
}

TEST(Calibration, ACaptureItCannotTrustIsRefusedWithTheReason)
{
    const GlobalPose body = standing(1.75f, 0.0f, 0.0f);
    const auto refusal = [&](const std::vector<std::array<TrackerSample, kTrackerRoleCount>>& steps) {
        const Result<Calibration> calibration = calibrate(steps, head_and_hands(), {});
        return calibration ? std::string("accepted") : calibration.error().message;
    };
    // A hand that moves 20 cm.
    auto moving = capture(body, askew_mounts());
    for (int s = 0; s < kSteps; ++s) moving[s][1].pose.position.z() += 0.2f * s / kSteps;
    EXPECT_NE(refusal(moving).find("you moved: the left_hand tracker moved"), std::string::npos) << refusal(moving);
    // A head lost for a third of it.
    auto lost = capture(body, askew_mounts());
    for (int s = 0; s < kSteps / 3; ++s) lost[s][0].flags = 0;
    EXPECT_NE(refusal(lost).find("the head tracker was lost for 3"), std::string::npos) << refusal(lost);
    // Hands raised, not at the sides.
    auto raised = capture(body, askew_mounts());
    for (auto& step : raised) step[2].pose.position.y() += 0.9f;
    EXPECT_NE(refusal(raised).find("not hanging at the side"), std::string::npos) << refusal(raised);
    // A child's height over this floor is fine, a giant's is not.
    auto giant = capture(body, askew_mounts());
    for (auto& step : giant)
        for (int r = 0; r < 3; ++r) step[r].pose.position.y() += 1.5f;
    EXPECT_NE(refusal(giant).find("not plausible"), std::string::npos) << refusal(giant);
    // No hands configured.
    InputCalibration head_only;
    head_only.configured_mask = role_bit(TrackerRole::Head);
    const Result<Calibration> no_hands = calibrate(capture(body, askew_mounts()), head_only, {});
    ASSERT_FALSE(no_hands);
    EXPECT_NE(no_hands.error().message.find("needs the head and both hands"), std::string::npos);
}

// Trackers worn 3-5 cm off their joints, each way, and turned as before.
std::array<RigidPose, kTrackerRoleCount> offset_mounts()
{
    std::array<RigidPose, kTrackerRoleCount> mounts = askew_mounts();
    mounts[0].position = Eigen::Vector3f(0.0f, 0.03f, -0.035f);  // the headset higher and farther forward
    mounts[1].position = Eigen::Vector3f(0.04f, -0.02f, 0.01f);
    mounts[2].position = Eigen::Vector3f(-0.02f, 0.0f, -0.045f);
    mounts[3].position = Eigen::Vector3f(0.0f, 0.0f, 0.05f);
    return mounts;
}

// The second pose: each joint of `body` stays put while its tracker turns
// about it, `degrees` either way about up (a wrist: about its forearm) and
// 0.8 of that about the body's left, each with its own period; but the head
// turns partly in the neck, as the training set's subjects do (0.4 of a
// turn, 0.5 of a nod), so its joint moves. `wander` moves the joints, as a
// user who does not keep still.
std::vector<std::array<TrackerSample, kTrackerRoleCount>> pivot(const GlobalPose& body,
                                                                const std::array<RigidPose, kTrackerRoleCount>& mounts,
                                                                float degrees = 25.0f, bool two_axes = true,
                                                                float wander = 0.0f, unsigned seed = 2)
{
    std::mt19937 random(seed);
    std::normal_distribution<float> noise(0.0f, 1.0f);
    const int steps = static_cast<int>(kPivotSeconds * 60.0);
    Eigen::Vector3f left = body.positions[joints::kLeftHip] - body.positions[joints::kRightHip];
    left.y() = 0.0f;
    left.normalize();
    std::vector<std::array<TrackerSample, kTrackerRoleCount>> samples(static_cast<std::size_t>(steps));
    for (int s = 0; s < steps; ++s)
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            const float t = s / 60.0f;
            RigidPose joint = body.joint(kTrackerJoint[r]);
            const bool hand = r == 1 || r == 2;
            const Eigen::Vector3f first =
                hand ? Eigen::Vector3f(joint.position -
                                       body.positions[r == 1 ? joints::kLeftElbow : joints::kRightElbow])
                     : Eigen::Vector3f::UnitY();
            const float around = degrees * std::sin(2.0f * pi_v<float> * t / 1.1f + r);
            const float nod = two_axes ? 0.8f * degrees * std::sin(2.0f * pi_v<float> * t / 0.7f) : 0.0f;
            joint.orientation = turn(around, first) * turn(nod, left) * joint.orientation;
            if (r == 0) {
                const Eigen::Vector3f& neck = body.positions[joints::kNeck];
                joint.position =
                    neck + turn(0.405f * around, first) * turn(0.505f * nod, left) * (joint.position - neck);
            }
            joint.position += wander * Eigen::Vector3f(std::sin(3.0f * t), 0.0f, std::cos(3.0f * t)) +
                              0.002f * Eigen::Vector3f(noise(random), noise(random), noise(random));
            TrackerSample& sample = samples[static_cast<std::size_t>(s)][r];
            sample.flags = kTrackerValid;
            sample.pose.orientation = (joint.orientation * mounts[r].orientation.conjugate()).normalized();
            sample.pose.position = joint.position - sample.pose.orientation * mounts[r].position;
        }
    return samples;
}

// Where a tracker sits on its joint, which standing cannot show: the second
// pose finds it within 3 mm for every tracker (the pelvis's too, when
// configured; the head's within 6, through the share of its turn in the neck), and the height measured from the head joint it finds is
// right where the standing capture alone is off by the headset's offset.
TEST(Calibration, TheSecondPoseFindsWhereEachTrackerSitsOnItsJoint)
{
    const std::array<RigidPose, kTrackerRoleCount> mounts = offset_mounts();
    for (const float yaw : {0.0f, 120.0f}) {
        SCOPED_TRACE(testing::Message() << "facing " << yaw << " deg");
        GlobalPose body = standing(1.80f, yaw, 0.0f);
        const Result<PivotOffsets> found =
            measure_pivot_offsets(pivot(body, mounts), InputCalibration(), {yaw * pi_v<float> / 180.0f, 1.80f});
        ASSERT_TRUE(found) << found.error().message;
        EXPECT_EQ(found->measured_mask, kAllRoles);
        for (int r = 0; r < kTrackerRoleCount; ++r)
            EXPECT_LT((found->offsets[r] - mounts[r].position).norm(), r == 0 ? 0.006f : 0.003f)
                << kTrackerRoleNames[r] << " found at " << found->offsets[r].transpose();

        const Result<Calibration> standing_only = calibrate(capture(body, mounts), head_and_hands(), {});
        const Result<Calibration> both = calibrate(capture(body, mounts), pivot(body, mounts), head_and_hands(), {});
        ASSERT_TRUE(standing_only && both) << (both ? standing_only.error().message : both.error().message);
        EXPECT_GT(std::abs(standing_only->height - 1.80f), 0.015f) << "the headset sits 3 cm below its joint";
        EXPECT_NEAR(both->height, 1.80f, 0.01f);
        EXPECT_EQ(both->offset_mask, kHeadAndHands);
        EXPECT_EQ(standing_only->offset_mask, 0);
        EXPECT_NE(both->describe().find("(standing and second pose)"), std::string::npos) << both->describe();
        // Applied, every tracker's joint is where the body has it, within the sway.
        InputCalibration input = head_and_hands();
        both->apply_to(input);
        const auto steps = capture(body, mounts);
        TrackerInput placed_input;
        PlacedTrackers placed;
        InputStage(input).apply(steps[0], placed_input, placed);
        for (int r = 0; r < 3; ++r)
            EXPECT_LT((placed.joints[r].position - body.positions[kTrackerJoint[r]]).norm(), 0.01f)
                << kTrackerRoleNames[r];
    }
}

TEST(Calibration, ASecondPoseItCannotTrustIsRefusedWithWhatToDo)
{
    const GlobalPose body = standing(1.75f, 0.0f, 0.0f);
    const std::array<RigidPose, kTrackerRoleCount> mounts = offset_mounts();
    const auto refusal = [&](const std::vector<std::array<TrackerSample, kTrackerRoleCount>>& steps) {
        const Result<Calibration> calibration = calibrate(capture(body, mounts), steps, head_and_hands(), {});
        return calibration ? std::string("accepted") : calibration.error().message;
    };
    EXPECT_EQ(refusal(pivot(body, mounts)), "accepted");
    // Turned about one axis only: the offset along it is not seen.
    const std::string one_axis = refusal(pivot(body, mounts, 25.0f, false));
    EXPECT_NE(one_axis.find("in the second pose, the head tracker turned 0 deg about a second axis"), std::string::npos)
        << one_axis;
    EXPECT_NE(one_axis.find("look left and right, then up and down more widely"), std::string::npos) << one_axis;
    // Barely turned.
    EXPECT_NE(refusal(pivot(body, mounts, 4.0f)).find("about a second axis, under the 6 it needs"), std::string::npos);
    // Walking about while turning.
    const std::string walking = refusal(pivot(body, mounts, 25.0f, true, 0.1f));
    EXPECT_NE(walking.find("you moved: in the second pose, the head joint wandered"), std::string::npos) << walking;
    EXPECT_NE(walking.find("keep the shoulders still"), std::string::npos) << walking;
    // A tracker that turns about a point 40 cm from its joint is not worn as configured.
    std::array<RigidPose, kTrackerRoleCount> far = mounts;
    far[1].position = Eigen::Vector3f(0.0f, 0.0f, 0.4f);
    const Result<PivotOffsets> elsewhere = measure_pivot_offsets(pivot(body, far), head_and_hands(), {0.0f, 1.75f});
    ASSERT_FALSE(elsewhere);
    EXPECT_NE(elsewhere.error().message.find("the left_hand tracker turned about a point 40 cm from where the "
                                             "configuration puts its joint: is it worn as configured?"),
              std::string::npos)
        << elsewhere.error().message;
    // A hand lost for half of it.
    auto lost = pivot(body, mounts);
    for (std::size_t s = 0; s < lost.size() / 2; ++s) lost[s][2].flags = 0;
    EXPECT_NE(refusal(lost).find("the right_hand tracker was lost for 5"), std::string::npos) << refusal(lost);
    EXPECT_NE(refusal(lost).find("of the second pose"), std::string::npos) << refusal(lost);
}

}  // namespace
}  // namespace relia::model
