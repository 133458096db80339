// SPDX-License-Identifier: Apache-2.0
#include "relia/data/joint_map.hpp"

#include <gtest/gtest.h>
#include <numbers>

using namespace relia;
using namespace relia::data;

namespace {

constexpr std::string_view kTrackedJoints = "head Head\nleft_wrist Hand_L\nright_wrist Hand_R\n";

void expect_error(const std::string& text, const std::string& needle)
{
    auto map = parse_joint_map(text, "bad.map");
    ASSERT_FALSE(map) << text;
    EXPECT_NE(map.error().message.find(needle), std::string::npos) << map.error().message;
}

}  // namespace

TEST(JointMap, ParsesAxesOptionsUnitsAndComments)
{
    auto map = parse_joint_map(
        "# comment\nunits m\nroot-offset add\npelvis Hips -Y X Z  # trailing\n"
        "left_wrist Hand_L X Y Z twist -45\nright_wrist Hand_R rotate 90 0 0 exact\n"
        "head Head\n",
        "m.map");
    ASSERT_TRUE(map) << map.error().message;
    EXPECT_EQ(map->metres_per_unit, 1.0);
    EXPECT_EQ(map->root_offset, RootOffset::Add);
    ASSERT_TRUE(map->joints[joints::kPelvis]);
    EXPECT_EQ(map->joints[joints::kPelvis]->source, "Hips");
    EXPECT_EQ(map->joints[joints::kPelvis]->axes.col(0), -Eigen::Vector3d::UnitY());
    EXPECT_EQ(map->joints[joints::kLeftWrist]->twist_deg, -45.0);
    EXPECT_EQ(map->joints[joints::kLeftWrist]->line, 5);
    // rotate 90 0 0: a quarter turn about the SMPL joint's x axis.
    const Eigen::Matrix3d& rotate = map->joints[joints::kRightWrist]->rotate;
    EXPECT_TRUE((rotate * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
    EXPECT_TRUE(map->joints[joints::kRightWrist]->exact);
    EXPECT_FALSE(map->joints[joints::kSpine1]);
}

TEST(JointMap, UnitsByNameOrNumber)
{
    const auto units = [](const std::string& u) {
        auto map = parse_joint_map("units " + u + "\npelvis Hips\n" + std::string(kTrackedJoints), "u.map");
        EXPECT_TRUE(map) << map.error().message;
        return map->metres_per_unit;
    };
    EXPECT_EQ(units("cm"), 0.01);
    EXPECT_EQ(units("mm"), 0.001);
    EXPECT_EQ(units("in"), 0.0254);
    EXPECT_NEAR(*units("asf"), 0.05644, 1e-5);  // CMU's "length 1/0.45": 1/0.45 inch
    EXPECT_EQ(units("0.3048"), 0.3048);
    EXPECT_FALSE(units("auto"));
}

TEST(JointMap, ErrorsNameTheLine)
{
    const std::string tracked(kTrackedJoints);
    expect_error("pelvis Hips\ntail Tail\n", "bad.map:2: \"tail\" is not an SMPL-22 joint");
    expect_error("pelvis Hips\npelvis Root\n", "bad.map:2: SMPL joint pelvis is mapped twice (first on line 1)");
    expect_error("pelvis Hips X X Z\n", "bad.map:1: axes X X Z do not form a rotation");
    expect_error("pelvis Hips -X Y Z\n", "do not form a rotation");
    expect_error("pelvis Hips X Y\n", "bad.map:1: expected three axes");
    expect_error("pelvis Hips X Y W\n", "axis \"W\"");
    expect_error("pelvis Hips W Y Z\n", "unknown option \"W\"");
    expect_error("pelvis Hips twist 5 X Y Z\n", "the axes come right after the source joint");
    expect_error("pelvis Hips rotate 1 2\n", "bad.map:1: expected \"rotate X-DEGREES Y-DEGREES Z-DEGREES\"");
    expect_error("units inches\npelvis Hips\n", "bad.map:1: unknown units");
    expect_error("units -2\npelvis Hips\n", "bad.map:1: unknown units");
    expect_error("root-offset sometimes\n", "bad.map:1: expected \"root-offset add|replace|auto\"");
    // from_chars reads "nan" and "inf": angles must be finite.
    expect_error("pelvis Hips X Y Z twist nan\n", "bad.map:1: expected \"twist DEGREES\"");
    expect_error("pelvis Hips X Y Z twist inf\n", "bad.map:1: expected \"twist DEGREES\"");
    expect_error("pelvis Hips rotate 0 nan 0\n", "bad.map:1: expected \"rotate");
    expect_error("pelvis Hips\nhead Head by-spine\n", "bad.map:2: by-spine is for the pelvis only");
}

TEST(JointMap, TheTrackedJointsAndTheRootMustBeMapped)
{
    expect_error("head Head\nleft_wrist L\nright_wrist R\n", "bad.map: the joint map must map pelvis (the root)");
    expect_error("pelvis Hips\nleft_wrist L\nright_wrist R\n",
                 "bad.map: the joint map must map head (a tracked joint: the animator's input)");
    expect_error("pelvis Hips\nhead Head\nright_wrist R\n", "must map left_wrist");
    expect_error("pelvis Hips\nhead Head\nleft_wrist L\n", "must map right_wrist");
}

TEST(JointMap, OneSourceJointDrivesOneSmplJoint)
{
    expect_error("pelvis Hips\nspine1 Spine\nspine2 Spine\n" + std::string(kTrackedJoints),
                 "bad.map:3: source joint Spine already drives spine1 (line 2)");
}

TEST(JointMap, AByteOrderMarkIsSkipped)
{
    // Saved by an editor as "UTF-8 with BOM": the first joint name must not
    // carry three invisible bytes.
    auto map = parse_joint_map("\xEF\xBB\xBFpelvis Hips\n" + std::string(kTrackedJoints), "bom.map");
    ASSERT_TRUE(map) << map.error().message;
    EXPECT_EQ(map->joints[joints::kPelvis]->source, "Hips");
}

TEST(JointMap, EveryBuiltInMapParses)
{
    for (std::string_view rig : {"bandai", "cmu", "daz", "mixamo"}) {
        const auto text = builtin_joint_map_text(rig);
        ASSERT_TRUE(text) << rig;
        auto map = parse_joint_map(*text, rig);
        ASSERT_TRUE(map) << map.error().message;
        for (int j = 0; j < kJointCount; ++j) {
            const bool two_joint_spine = j == joints::kSpine2 && (rig == "bandai" || rig == "daz");
            const bool no_toes = (j == joints::kLeftFoot || j == joints::kRightFoot) && rig == "daz";
            if (two_joint_spine || no_toes) {
                EXPECT_FALSE(map->joints[j]) << rig << " " << kJointNames[j];
                continue;
            }
            EXPECT_TRUE(map->joints[j]) << rig << " " << kJointNames[j];
        }
    }
    EXPECT_FALSE(builtin_joint_map_text("vicon"));
    EXPECT_EQ(builtin_rig_names(), "bandai, cmu, daz, mixamo");
}
