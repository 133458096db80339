// SPDX-License-Identifier: Apache-2.0
#include "relia/data/retarget.hpp"

#include "relia/data/bvh_describe.hpp"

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
    auto map = parse_joint_map("pelvis Hips\nhead Kopf\nleft_wrist Hand_L\nright_wrist Hand_R\n", "m.map");
    ASSERT_TRUE(map) << map.error().message;
    auto result = retarget(*motion, *map, 30.0);
    ASSERT_FALSE(result);
    EXPECT_NE(result.error().message.find("m.map:2: source joint \"Kopf\" (for head) is not in the BVH hierarchy"),
              std::string::npos)
        << result.error().message;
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

namespace {

// The Bandai map with `joint`'s line given `extra` options, and the pelvis
// aligned by its hips (the default), not by-spine.
std::string bandai_map_with(std::string_view source_joint, const std::string& extra)
{
    std::string map(bandai_joint_map_text());
    map.erase(map.find("  by-spine"), 10);
    // The line (not a comment) whose source joint it is.
    std::size_t at = 0;
    while ((at = map.find(" " + std::string(source_joint) + " ", at + 1)) != std::string::npos)
        if (map[map.rfind('\n', at) + 1] != '#') break;
    map.insert(map.find('\n', at), " " + extra);
    return map;
}

const RetargetReport::Check* find_check(const RetargetReport& report, std::string_view what)
{
    for (const auto& c : report.checks)
        if (c.what.find(what) != std::string::npos) return &c;
    return nullptr;
}

double degrees(float radians) { return radians * 180.0 / std::numbers::pi; }

// How far joint `j`'s rotation in frame `f` is from the pose it came from, degrees.
double joint_error_deg(const Retargeted& result, const std::vector<LocalPose>& poses, int j, std::size_t f = 0)
{
    return degrees(rotation_angle_between(result.recording.frames[f].rotations[j], poses[f].rotations[j]));
}

}  // namespace

TEST(Retarget, RecoversAKnownPoseThroughTheBandaiRigAndFailsTheChecksForAWrongHeadOrHand)
{
    // The Bandai rig: MotionBuilder-style axes, a ground-level joint_Root, two
    // spine joints (spine2 absent), centimetres, read through the built-in map.
    std::mt19937 rng(11);
    const SyntheticRig rig = SyntheticRig::bandai();
    const auto poses = relia::testing::anatomical_poses(rig, 60, rng);
    const Retargeted good = run(rig, poses, std::string(bandai_joint_map_text()));
    expect_same_motion(poses, good.recording);
    EXPECT_NEAR(good.report.units_to_metres, 0.01, 1e-12);
    EXPECT_NEAR(good.report.leg_scale, 1.0, 1e-6);
    EXPECT_LT(good.report.mean_bone_error_deg(), 0.01);
    EXPECT_EQ(good.report.failed_checks(), 0) << format_report(good.report);
    EXPECT_FALSE(good.report.suspicious()) << format_report(good.report);

    // The checks compare the mapped frames with the source's own geometry,
    // so a map whose axes are wrong fails them (the old orientation error
    // compared a frame with itself and read 0.00 for any map).

    struct Case {
        std::string_view source, options, check;
    };
    for (const Case& c :
         {Case{"Head", "rotate 0 98 0", "head frame"}, Case{"Hand_L", "rotate 180 0 0", "left thumb side"},
          Case{"Hand_R", "rotate 90 0 0", "right thumb side"},
          Case{"Hand_L", "rotate 0 0 90", "left hand along the forearm"},
          Case{"LowerArm_R", "twist 90", "right elbow hinge in the forearm frame"},
          Case{"UpperArm_L", "twist 90", "left elbow hinge in the upper arm frame"},
          Case{"LowerLeg_L", "twist 90", "left knee hinge in the shin frame"},
          Case{"Hips", "rotate 30 0 0", "pelvis frame"}}) {
        const Retargeted bad = run(rig, poses, bandai_map_with(c.source, std::string(c.options)));
        const auto* check = find_check(bad.report, c.check);
        ASSERT_NE(check, nullptr) << c.check;
        EXPECT_TRUE(check->failed()) << c.source << " " << c.options << "\n" << format_report(bad.report);
        EXPECT_NE(format_report(bad.report).find("<- check the joint map"), std::string::npos);
    }
}

TEST(Retarget, ThePelvisFollowsTheHipLineNotALeaningLumbarBone)
{
    // A rig whose first spine bone leans 35 degrees forward: aligned by that
    // bone, the pelvis would pitch with it; by the hip line it stays exact.
    std::mt19937 rng(12);
    SyntheticRig rig = SyntheticRig::random(rng);
    const Skeleton smpl;
    const Eigen::Vector3d lumbar = smpl.bone_offset(joints::kSpine1).cast<double>();
    rig.bone_override[joints::kSpine1] = Eigen::AngleAxisd(35.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitX()) *
                                         Eigen::Vector3d(0.0, lumbar.norm(), 0.0);
    const auto poses = relia::testing::anatomical_poses(rig, 20, rng);
    const Retargeted result = run(rig, poses, rig.joint_map());
    for (std::size_t f = 0; f < poses.size(); ++f)
        EXPECT_LT(joint_error_deg(result, poses, joints::kPelvis, f), 0.05) << "frame " << f;
    expect_same_motion(poses, result.recording);

    // by-spine aligns it by that bone instead: the pelvis pitches with it.
    std::string by_spine = rig.joint_map();
    by_spine.insert(by_spine.find('\n', by_spine.find("pelvis ")), " by-spine");
    const Retargeted leaning = run(rig, poses, by_spine);
    EXPECT_GT(joint_error_deg(leaning, poses, joints::kPelvis), 20.0);
}

TEST(Retarget, RotateMapsAJointThatSitsOffEveryAxis)
{
    // A hand frame 21-25 degrees off the forearm's axes: no signed axis
    // triple or twist can say so, `rotate` can.
    std::mt19937 rng(13);
    SyntheticRig rig = SyntheticRig::bandai();
    const Eigen::Matrix3d off = (Eigen::AngleAxisd(25 * kRadiansPerDegree, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(-12 * kRadiansPerDegree, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(21 * kRadiansPerDegree, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
    rig.axes[joints::kRightWrist] = rig.axes[joints::kRightWrist] * off;
    const auto poses = relia::testing::anatomical_poses(rig, 20, rng);
    expect_same_motion(poses, run(rig, poses, bandai_map_with("Hand_R", "rotate 21 -12 25")).recording);
    const Retargeted plain = run(rig, poses, std::string(bandai_joint_map_text()));
    EXPECT_GT(joint_error_deg(plain, poses, joints::kRightWrist), 20.0);
}

TEST(Retarget, ExactKeepsAJointsAxesAsWritten)
{
    // A rig whose forearm bone points 20 degrees off SMPL's: by default the
    // elbow frame is corrected onto the bone; `exact` keeps the map's frame.
    std::mt19937 rng(14);
    SyntheticRig rig = SyntheticRig::random(rng);
    const Skeleton smpl;
    const Eigen::Vector3d forearm = smpl.bone_offset(joints::kLeftWrist).cast<double>();
    rig.bone_override[joints::kLeftWrist] =
        Eigen::AngleAxisd(20.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()) * forearm;
    const auto poses = relia::testing::anatomical_poses(rig, 10, rng);
    std::string map = rig.joint_map();
    const std::string line = "left_elbow " + rig.names[joints::kLeftElbow];
    map.insert(map.find('\n', map.find(line)), " exact");
    const Retargeted exact = run(rig, poses, map);
    EXPECT_LT(joint_error_deg(exact, poses, joints::kLeftElbow), 0.05);
    const Retargeted corrected = run(rig, poses, rig.joint_map());
    EXPECT_GT(joint_error_deg(corrected, poses, joints::kLeftElbow), 10.0);
}

TEST(Retarget, APositionChannelAddedToTheRootOffsetIsDetected)
{
    // The root's OFFSET holds the standing height and its channels move
    // about it: replacing the offset would sink the body 0.9 m under the floor.
    std::mt19937 rng(15);
    SyntheticRig rig = SyntheticRig::random(rng);
    rig.root_offset_added = Eigen::Vector3d(0.0, 0.9, 0.0);
    const auto poses = relia::testing::anatomical_poses(rig, 20, rng);
    const Retargeted automatic = run(rig, poses, rig.joint_map());
    EXPECT_TRUE(automatic.report.positions_add_to_offset);
    expect_same_motion(poses, automatic.recording);
    EXPECT_TRUE(automatic.report.warnings.empty()) << format_report(automatic.report);

    const Retargeted added = run(rig, poses, rig.joint_map() + "root-offset add\n");
    expect_same_motion(poses, added.recording);

    // Told to replace, it does, and says the feet are under the floor.
    const Retargeted replaced = run(rig, poses, rig.joint_map() + "root-offset replace\n");
    EXPECT_FALSE(replaced.report.positions_add_to_offset);
    EXPECT_LT(replaced.report.foot_height_m, -0.5);
    ASSERT_FALSE(replaced.report.warnings.empty());
    EXPECT_NE(replaced.report.warnings[0].find("below the floor"), std::string::npos) << replaced.report.warnings[0];
}

TEST(Retarget, ZeroLengthSourceBonesAreReportedNotScoredAsPerfect)
{
    std::mt19937 rng(16);
    SyntheticRig rig = SyntheticRig::random(rng);
    rig.bone_override[joints::kNeck] = Eigen::Vector3d::Zero();  // neck at the chest joint
    const auto poses = relia::testing::anatomical_poses(rig, 10, rng);
    const Retargeted result = run(rig, poses, rig.joint_map());
    bool found = false;
    for (const auto& bone : result.report.bones)
        if (bone.from == joints::kSpine3 && bone.to == joints::kNeck) {
            found = true;
            EXPECT_EQ(bone.frames, 0);
            EXPECT_TRUE(bone.flagged());
        }
    EXPECT_TRUE(found);
    const std::string table = format_report(result.report);
    EXPECT_NE(table.find("spine3 -> neck"), std::string::npos) << table;
    EXPECT_NE(table.find("not measured: the source bone has no length"), std::string::npos) << table;
    EXPECT_NE(table.find("keeps the map's axes uncorrected"), std::string::npos) << table;
}

TEST(Retarget, UnitsComeFromTheLegLengthAndAnImplausibleScaleWarns)
{
    std::mt19937 rng(17);
    SyntheticRig rig = SyntheticRig::random(rng);
    const auto poses = relia::testing::anatomical_poses(rig, 5, rng);
    std::string map = rig.joint_map();
    map.replace(map.find("units 1"), 7, "units auto");
    for (double per_metre : {1.0, 100.0, 1000.0}) {
        rig.units_per_metre = per_metre;
        const Retargeted result = run(rig, poses, map);
        EXPECT_NEAR(result.report.units_to_metres, 1.0 / per_metre, 1e-12);
        EXPECT_TRUE(result.report.warnings.empty()) << format_report(result.report);
        expect_same_motion(poses, result.recording);
    }
    // Centimetres read as metres: 78 m legs.
    rig.units_per_metre = 100.0;
    std::string metres = map;
    metres.replace(metres.find("units auto"), 10, "units m");
    const Retargeted wrong = run(rig, poses, metres);
    ASSERT_FALSE(wrong.report.warnings.empty());
    EXPECT_NE(wrong.report.warnings[0].find("the legs measure 78.1"), std::string::npos) << wrong.report.warnings[0];
}

TEST(Retarget, UnmappedLegsAreAWarning)
{
    std::mt19937 rng(18);
    const SyntheticRig rig = SyntheticRig::bandai();
    std::string map(bandai_joint_map_text());
    for (std::string_view leg : {"right_hip ", "right_knee ", "right_ankle ", "right_foot "}) {
        const auto at = map.find(leg);
        map.erase(at, map.find('\n', at) - at + 1);
    }
    const Retargeted result = run(rig, relia::testing::anatomical_poses(rig, 5, rng), map);
    ASSERT_FALSE(result.report.warnings.empty());
    EXPECT_NE(result.report.warnings[0].find("legs not mapped (right_hip, right_knee, right_ankle)"), std::string::npos)
        << result.report.warnings[0];
    EXPECT_TRUE(result.report.suspicious());
}

TEST(Retarget, TheBuiltInCmuDazAndMixamoMapsRecoverTheirRigs)
{
    for (std::string_view rig_name : {"cmu", "daz", "mixamo"}) {
        std::mt19937 rng(19);
        const std::string map(*builtin_joint_map_text(rig_name));
        const SyntheticRig rig = SyntheticRig::from_map(map);
        const auto poses = relia::testing::anatomical_poses(rig, 30, rng);
        const Retargeted result = run(rig, poses, map);
        expect_same_motion(poses, result.recording);
        EXPECT_EQ(result.report.failed_checks(), 0) << rig_name << "\n" << format_report(result.report);
        EXPECT_TRUE(result.report.warnings.empty()) << rig_name << "\n" << format_report(result.report);
    }
}

TEST(Describe, SuggestsTheAxesOfAStandingRig)
{
    // A frame standing with the arms hanging: --describe reads each joint's
    // axes in body directions and suggests the map lines that describe the
    // rig (within a degree: SMPL's mean shape does not stand quite square).
    SyntheticRig rig = SyntheticRig::bandai();
    rig.axes[joints::kLeftWrist] =
        rig.axes[joints::kLeftWrist] *
        Eigen::AngleAxisd(23 * kRadiansPerDegree, Eigen::Vector3d::UnitY()).toRotationMatrix();
    LocalPose standing = LocalPose::rest(Eigen::Vector3f(0.0f, 0.95f, 0.0f));
    standing.rotations[joints::kLeftShoulder] =
        Eigen::Quaternionf(Eigen::AngleAxisf(-1.5708f, Eigen::Vector3f::UnitZ()));
    standing.rotations[joints::kRightShoulder] =
        Eigen::Quaternionf(Eigen::AngleAxisf(1.5708f, Eigen::Vector3f::UnitZ()));
    auto motion = parse_bvh(rig.bvh({standing}, 1.0 / 30.0), "standing.bvh");
    ASSERT_TRUE(motion) << motion.error().message;
    auto map = parse_joint_map(bandai_joint_map_text(), "bandai");

    auto text = describe_bvh(*motion, 0, &*map);
    ASSERT_TRUE(text) << text.error().message;
    EXPECT_NE(text->find("body left from the mapped hips"), std::string::npos) << *text;
    for (std::string_view line :
         {"pelvis Hips -Y X Z", "spine1 Spine Z X Y", "left_elbow LowerArm_L X Y Z", "right_elbow LowerArm_R X -Y -Z",
          "right_ankle Foot_R Y -Z -X", "left_wrist Hand_L X Y Z rotate ", "(axes 23 degrees off"})
        EXPECT_NE(text->find(line), std::string::npos) << line << "\n" << *text;

    // Without a map, the left-right names (_L/_R) give the body directions.
    auto plain = describe_bvh(*motion, 0, nullptr);
    ASSERT_TRUE(plain);
    EXPECT_NE(plain->find("body left from left-right joint names"), std::string::npos) << *plain;
    EXPECT_NE(plain->find("  Hips "), std::string::npos) << *plain;
    EXPECT_FALSE(describe_bvh(*motion, 1, nullptr));  // one frame only
}
