#include "relia/data/retarget.hpp"

#include "relia/core/rotations.hpp"
#include "synthetic_bvh.hpp"

#include <gtest/gtest.h>
#include <numbers>

using namespace relia;
using namespace relia::replay;
using namespace relia::data;
using relia::testing::SyntheticRig;

namespace {

// Retargets the rig's BVH of `poses` with `map_text` at the source rate.
Retargeted run(const SyntheticRig& rig, const std::vector<LocalPose>& poses, const std::string& map_text)
{
    auto motion = parse_bvh(rig.bvh(poses, 1.0 / 30.0), "synthetic.bvh");
    EXPECT_TRUE(motion) << motion.error().message;
    auto map = parse_joint_map(map_text, "map");
    EXPECT_TRUE(map) << map.error().message;
    auto result = retarget(*motion, *map, 30.0);
    EXPECT_TRUE(result) << result.error().message;
    return std::move(result).value();
}

void expect_same_motion(const std::vector<LocalPose>& expected, const Recording& got)
{
    ASSERT_EQ(got.frames.size(), expected.size());
    for (std::size_t f = 0; f < expected.size(); ++f) {
        for (int j = 0; j < kJointCount; ++j)
            EXPECT_LT(rotation_angle_between(got.frames[f].rotations[j], expected[f].rotations[j]), 2e-4f)
                << "frame " << f << " joint " << kJointNames[j];
        EXPECT_LT((got.frames[f].root_position - expected[f].root_position).norm(), 1e-4f) << "frame " << f;
    }
}

}  // namespace

TEST(JointMap, ParsesAxesTwistUnitsAndComments)
{
    auto map = parse_joint_map(
        "# comment\nunits m\npelvis Hips -Y X Z  # trailing\nleft_wrist Hand_L X Y Z twist -45\n", "m.map");
    ASSERT_TRUE(map) << map.error().message;
    EXPECT_EQ(map->units, JointMap::Units::Metres);
    ASSERT_TRUE(map->joints[0]);
    EXPECT_EQ(map->joints[0]->source, "Hips");
    EXPECT_EQ(map->joints[0]->axes.col(0), -Eigen::Vector3d::UnitY());
    EXPECT_EQ(map->joints[20]->twist_deg, -45.0);
    EXPECT_FALSE(map->joints[3]);
}

TEST(JointMap, ErrorsNameTheLine)
{
    const auto expect_error = [](const std::string& text, const std::string& needle) {
        auto map = parse_joint_map(text, "bad.map");
        ASSERT_FALSE(map) << text;
        EXPECT_NE(map.error().message.find(needle), std::string::npos) << map.error().message;
    };
    expect_error("pelvis Hips\ntail Tail\n", "bad.map:2: \"tail\" is not an SMPL-22 joint");
    expect_error("pelvis Hips\npelvis Root\n", "bad.map:2: SMPL joint pelvis is mapped twice");
    expect_error("pelvis Hips X X Z\n", "bad.map:1: axes X X Z do not form a rotation");
    expect_error("pelvis Hips -X Y Z\n", "do not form a rotation");
    expect_error("pelvis Hips W Y Z\n", "axis \"W\"");
    expect_error("units inches\npelvis Hips\n", "bad.map:1: unknown units");
    expect_error("head Head\n", "must map pelvis");
    // from_chars reads "nan" and "inf": a twist must be a finite angle.
    expect_error("pelvis Hips X Y Z twist nan\n", "bad.map:1: expected \"twist DEGREES\"");
    expect_error("pelvis Hips X Y Z twist inf\n", "bad.map:1: expected \"twist DEGREES\"");
    ASSERT_TRUE(parse_joint_map(bandai_joint_map_text(), "bandai"));
}

TEST(Retarget, RecoversAKnownPoseThroughTheBandaiRig)
{
    // The Bandai rig: MotionBuilder-style axes, a ground-level joint_Root, two
    // spine joints (spine2 absent), centimetres, read through the built-in map.
    std::mt19937 rng(1);
    const SyntheticRig rig = SyntheticRig::bandai();
    const auto poses = relia::testing::random_poses(rig, 20, 0.8, rng);
    const Retargeted result = run(rig, poses, std::string(bandai_joint_map_text()));
    expect_same_motion(poses, result.recording);
    EXPECT_NEAR(result.report.units_to_metres, 0.01, 1e-12);
    EXPECT_NEAR(result.report.leg_scale, 1.0, 1e-6);
    EXPECT_LT(result.report.mean_bone_error_deg(), 0.01);
    EXPECT_LT(result.report.max_orientation_error_deg(), 0.01);
    EXPECT_EQ(result.report.orientations.size(), 3u);
}

TEST(Retarget, TwistTurnsAJointFrameAboutItsBone)
{
    // A rig whose left hand frame is turned 30 degrees about the forearm; the
    // map says so with "twist 30", and the pose comes back.
    std::mt19937 rng(6);
    SyntheticRig rig = SyntheticRig::bandai();
    const Skeleton smpl;
    const Eigen::Vector3d forearm = smpl.bone_offset(20).cast<double>().normalized();
    rig.axes[20] = rig.axes[20] * Eigen::AngleAxisd(30.0 * std::numbers::pi / 180.0, forearm).toRotationMatrix();
    const auto poses = relia::testing::random_poses(rig, 10, 0.6, rng);
    std::string map(bandai_joint_map_text());
    const std::string hand = "Hand_L       X  Y  Z";
    map.replace(map.find(hand), hand.size(), hand + " twist 30");
    expect_same_motion(poses, run(rig, poses, map).recording);
    // Without the twist the hand is off by those 30 degrees.
    const Retargeted plain = run(rig, poses, std::string(bandai_joint_map_text()));
    EXPECT_NEAR(rotation_angle_between(plain.recording.frames[3].rotations[20], poses[3].rotations[20]) * 180 /
                    std::numbers::pi,
                30.0, 0.5);
}

TEST(Retarget, RecoversAKnownPoseWithRandomAxesAndChannelOrders)
{
    for (unsigned seed = 0; seed < 5; ++seed) {
        std::mt19937 rng(seed);
        const SyntheticRig rig = SyntheticRig::random(rng);
        const auto poses = relia::testing::random_poses(rig, 10, 1.2, rng);
        const Retargeted result = run(rig, poses, rig.joint_map());
        expect_same_motion(poses, result.recording);
        EXPECT_NEAR(result.report.units_to_metres, 1.0, 1e-12);
        for (const auto& bone : result.report.bones) EXPECT_LT(bone.max_deg, 0.05) << "seed " << seed;
    }
}

TEST(Retarget, ABadJointMapShowsInTheReport)
{
    // Left and right arms swapped: the bones point the wrong way.
    std::mt19937 rng(2);
    const SyntheticRig rig = SyntheticRig::bandai();
    const auto poses = relia::testing::random_poses(rig, 10, 0.5, rng);
    std::string map(bandai_joint_map_text());
    for (const auto& [a, b] :
         {std::pair{"UpperArm_L", "UpperArm_X"}, {"UpperArm_R", "UpperArm_L"}, {"UpperArm_X", "UpperArm_R"}})
        map.replace(map.find(a), std::string(a).size(), b);
    auto motion = parse_bvh(rig.bvh(poses, 1.0 / 30.0), "synthetic.bvh");
    auto result = retarget(*motion, *parse_joint_map(map, "swapped"), 30.0);
    // The shoulders now descend from the wrong collars.
    ASSERT_FALSE(result);
    EXPECT_NE(result.error().message.find("does not descend from"), std::string::npos) << result.error().message;

    // Shifted by one joint (left_collar left out, left_shoulder on Shoulder_L):
    // the source upper arm now turns inside what SMPL takes for one bone.
    std::string shifted(bandai_joint_map_text());
    shifted.erase(shifted.find("left_collar "),
                  shifted.find("\n", shifted.find("left_collar ")) - shifted.find("left_collar ") + 1);
    shifted.replace(shifted.find("UpperArm_L"), 10, "Shoulder_L");
    const auto big_poses = relia::testing::random_poses(rig, 20, 1.2, rng);
    auto big_motion = parse_bvh(rig.bvh(big_poses, 1.0 / 30.0), "synthetic.bvh");
    auto off = retarget(*big_motion, *parse_joint_map(shifted, "shifted"), 30.0);
    ASSERT_TRUE(off) << off.error().message;
    const std::string table = format_report(off->report);
    const auto row = table.find("left_shoulder -> left_elbow");
    ASSERT_NE(row, std::string::npos) << table;
    EXPECT_NE(table.find("check the joint map", row), std::string::npos) << table;
    EXPECT_GT(off->report.mean_bone_error_deg(), 1.0) << table;
}

TEST(Retarget, MissingSourceJointIsAClearError)
{
    const SyntheticRig rig = SyntheticRig::bandai();
    std::mt19937 rng(3);
    auto motion = parse_bvh(rig.bvh(relia::testing::random_poses(rig, 2, 0.1, rng), 1.0 / 30.0), "s.bvh");
    auto result = retarget(*motion, *parse_joint_map("pelvis Hips\nhead Kopf\n", "m"), 30.0);
    ASSERT_FALSE(result);
    EXPECT_NE(result.error().message.find("\"Kopf\" (for head) is not in the BVH hierarchy"), std::string::npos);
}

TEST(Retarget, ResamplesToTheModelRate)
{
    const SyntheticRig rig = SyntheticRig::bandai();
    std::mt19937 rng(4);
    auto motion = parse_bvh(rig.bvh(relia::testing::random_poses(rig, 30, 0.3, rng), 1.0 / 30.0), "s.bvh");
    auto result = retarget(*motion, *parse_joint_map(bandai_joint_map_text(), "b"));
    ASSERT_TRUE(result);
    EXPECT_EQ(result->recording.frame_rate, 60.0);
    EXPECT_EQ(result->recording.frames.size(), 59u);
}
