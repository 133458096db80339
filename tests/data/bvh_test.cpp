// SPDX-License-Identifier: Apache-2.0
#include "relia/data/bvh.hpp"
#include "relia/data/retarget.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>

using namespace relia;
using namespace relia::data;
using Eigen::Vector3d;

namespace {

// Root with XYZ positions and YXZ rotations, a child with ZYX rotations and
// no positions, and an End Site.
constexpr const char* kTwoBones = R"(HIERARCHY
ROOT hip
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT knee
  {
    OFFSET 0 -40 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 -45 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0   0 0 0   0 0 0
10 90 5   90 0 0   0 0 -90
)";

}  // namespace

TEST(Bvh, ParsesHierarchyChannelsAndFrames)
{
    auto m = parse_bvh(kTwoBones, "two.bvh");
    ASSERT_TRUE(m) << m.error().message;
    ASSERT_EQ(m->joints.size(), 3u);
    EXPECT_EQ(m->joints[1].name, "knee");
    EXPECT_EQ(m->joints[1].parent, 0);
    EXPECT_TRUE(m->joints[2].end_site);
    EXPECT_EQ(m->joints[2].name, "knee/End Site");
    EXPECT_EQ(m->channel_count, 9);
    EXPECT_EQ(m->joints[1].first_channel, 6);
    EXPECT_EQ(m->frame_count, 2);
    EXPECT_EQ(m->frame_rate(), 30.0);  // 0.0333333 s snaps to 30 Hz
    EXPECT_EQ(m->find("knee"), 1);
    EXPECT_EQ(m->find("ankle"), -1);
}

TEST(Bvh, ForwardKinematicsAppliesChannelsInTheirListedOrder)
{
    auto m = parse_bvh(kTwoBones, "two.bvh");
    ASSERT_TRUE(m);
    std::vector<Eigen::Quaterniond> rot;
    std::vector<Vector3d> pos;
    m->forward(0, rot, pos);
    EXPECT_TRUE(pos[1].isApprox(Vector3d(0, 50, 0)));
    EXPECT_TRUE(pos[2].isApprox(Vector3d(0, 5, 0)));
    // Frame 1: hip turned 90 about y, knee -90 about x (last of Z Y X).
    // Hip Ry(90) keeps -y bones pointing down; knee Rx(-90) turns (0,-45,0)
    // into (0,0,45) in hip space, and Ry(90) maps +z to +x.
    m->forward(1, rot, pos);
    EXPECT_TRUE(pos[0].isApprox(Vector3d(10, 90, 5)));
    EXPECT_TRUE(pos[1].isApprox(Vector3d(10, 50, 5)));
    EXPECT_TRUE(pos[2].isApprox(Vector3d(10 + 45, 50, 5), 1e-9)) << pos[2].transpose();
}

TEST(Bvh, ErrorsNameTheFileAndLine)
{
    std::string broken = kTwoBones;
    broken.replace(broken.find("Zrotation Yrotation"), 9, "Wrotation");
    auto m = parse_bvh(broken, "broken.bvh");
    ASSERT_FALSE(m);
    EXPECT_NE(m.error().message.find("broken.bvh:9:"), std::string::npos) << m.error().message;
    EXPECT_NE(m.error().message.find("Wrotation"), std::string::npos);

    std::string not_a_number = kTwoBones;
    not_a_number.replace(not_a_number.rfind("-90"), 3, "x");
    m = parse_bvh(not_a_number, "letter.bvh");
    ASSERT_FALSE(m);
    EXPECT_NE(m.error().message.find("letter.bvh:20: frame 1, channel 8: missing or non-numeric value"),
              std::string::npos)
        << m.error().message;

    EXPECT_FALSE(parse_bvh("HIERARCHY\nROOT a\n{\nOFFSET 0 0\n", "cut.bvh"));
    EXPECT_FALSE(parse_bvh("MOTION\n", "nohier.bvh"));
    std::string nan = kTwoBones;
    nan.replace(nan.rfind("-90"), 3, "nan");
    EXPECT_FALSE(parse_bvh(nan, "nan.bvh"));
}

// An OFFSET of -0.77e77 (found by fuzz_bvh) parsed, then made a retargeting
// check NaN, and a NaN check passed: such a skeleton is refused where it is read.
TEST(Bvh, AnOffsetOrAValueNoTakeHasIsRefusedWithWhereItIs)
{
    // kTwoBones with `from` (its first match, or its last) replaced by `to`: the parser's message.
    const auto refusal = [](const std::string& from, bool last, const std::string& to) {
        std::string text = kTwoBones;
        text.replace(last ? text.rfind(from) : text.find(from), from.size(), to);
        const auto parsed = parse_bvh(text, "broken.bvh");
        return parsed ? std::string("parsed") : parsed.error().message;
    };
    EXPECT_NE(refusal("0 -40 0", false, "0 -40 -0.7740885e77")
                  .find("broken.bvh:8: OFFSET value -7.74089e+76 in knee is no bone length"),
              std::string::npos);
    // A channel value as absurd (found by fuzz_bvh: a position of 9.1e128).
    EXPECT_NE(refusal("10 90 5", true, "10 9.1e128 5")
                  .find("broken.bvh:20: frame 1, channel 1: 9.1e+128 is no position or angle"),
              std::string::npos);
    EXPECT_EQ(refusal("0 -40 0", false, "0 -999999 0"), "parsed");  // a kilometre in millimetres is still read
}

TEST(RetargetCheck, ANaNValueFails)
{
    const RetargetReport::Check nan{"head seen from the hips", std::nan(""), 10.0, 1};
    EXPECT_TRUE(nan.failed());
    const RetargetReport::Check unmeasured{"head seen from the hips", 0.0, 10.0, 0};
    EXPECT_FALSE(unmeasured.failed());
}

// Files that end before the frames they declare (8 of the CMU takes in the
// PFNN release declare one more than they hold) keep the whole frames they
// have, and say so; the values that are there are read as they are.
TEST(Bvh, AFileThatEndsEarlyKeepsItsWholeFramesWithAWarning)
{
    std::string one_short = kTwoBones;
    one_short.replace(one_short.find("Frames: 2"), 9, "Frames: 3");
    auto m = parse_bvh(one_short, "one-short.bvh");
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->frame_count, 2);
    ASSERT_EQ(m->values.size(), 18u);
    EXPECT_EQ(m->values[17], -90.0);
    ASSERT_EQ(m->warnings.size(), 1u);
    EXPECT_EQ(m->warnings[0], "declares 3 frames (Frames:) but holds 2: read the 2 whole frames");

    std::string cut = kTwoBones;
    cut.resize(cut.size() - 8);  // frame 1 loses its last values
    m = parse_bvh(cut, "cut.bvh");
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->frame_count, 1);
    ASSERT_EQ(m->warnings.size(), 1u);
    EXPECT_EQ(m->warnings[0], "declares 2 frames (Frames:) but holds 1 and part of another: read the 1 whole frames");

    EXPECT_TRUE(parse_bvh(kTwoBones, "two.bvh")->warnings.empty());
}

// An untrusted frame count never sizes a buffer beyond what the text can
// hold, and frame times are bounded to the rates the project accepts.
TEST(Bvh, AHugeFrameCountOrAnAbsurdFrameTimeIsAnErrorNotAnAbort)
{
    std::string huge = kTwoBones;
    huge.replace(huge.find("Frames: 2"), 9, "Frames: 2000000000");
    auto m = parse_bvh(huge, "huge.bvh");
    ASSERT_FALSE(m);
    EXPECT_NE(m.error().message.find("huge.bvh:17: Frames: 2000000000 x 9 channels is more values than the file holds"),
              std::string::npos)
        << m.error().message;

    for (const char* time : {"1e-12", "100000", "0.0001"}) {
        std::string odd = kTwoBones;
        odd.replace(odd.find("0.0333333"), 9, time);
        m = parse_bvh(odd, "odd.bvh");
        ASSERT_FALSE(m) << time;
        EXPECT_NE(m.error().message.find("expected \"Frame Time: SECONDS\" for 1 to 1000 frames per second"),
                  std::string::npos)
            << m.error().message;
    }
    std::string empty = kTwoBones;
    empty.replace(empty.find("Frames: 2"), 9, "Frames: 0");
    empty = empty.substr(0, empty.find("0 90 0"));
    m = parse_bvh(empty, "empty.bvh");
    ASSERT_FALSE(m);
    EXPECT_NE(m.error().message.find("empty.bvh:17: no frames"), std::string::npos) << m.error().message;
}
