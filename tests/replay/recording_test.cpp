// SPDX-License-Identifier: Apache-2.0
#include "relia/replay/recording.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <limits>
#include <random>

using namespace relia;
using namespace relia::replay;

namespace {

Recording sample_recording(int frames, double rate = 30.0)
{
    std::mt19937 rng(5);
    std::normal_distribution<float> n;
    Recording rec;
    rec.frame_rate = rate;
    rec.provenance = "unit test";
    rec.licence = "CC0";
    for (int f = 0; f < frames; ++f) {
        LocalPose pose;
        for (auto& q : pose.rotations) q = Eigen::Quaternionf(n(rng), n(rng), n(rng), n(rng)).normalized();
        pose.root_position = Eigen::Vector3f(n(rng), n(rng), n(rng));
        rec.frames.push_back(pose);
    }
    return rec;
}

std::filesystem::path temp_path(const std::string& name) { return std::filesystem::path(::testing::TempDir()) / name; }

template <class T>
void poke(std::vector<std::byte>& bytes, std::size_t offset, T value)
{
    std::memcpy(bytes.data() + offset, &value, sizeof value);
}

constexpr std::size_t kFrameSize = 22 * 16 + 12;
// Header of sample_recording(): 44 fixed bytes + "unit test" (9) + "CC0" (3).
constexpr std::size_t kHeaderSize = 44 + 9 + 3;

}  // namespace

TEST(Recording, WriteReadRoundTrip)
{
    const Recording rec = sample_recording(17);
    const auto path = temp_path("round-trip.rrec");
    ASSERT_TRUE(write_recording(rec, path));
    EXPECT_EQ(std::filesystem::file_size(path), kHeaderSize + 17 * kFrameSize);
    auto back = read_recording(path);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->frame_rate, 30.0);
    EXPECT_EQ(back->provenance, "unit test");
    EXPECT_EQ(back->licence, "CC0");
    ASSERT_EQ(back->frames.size(), 17u);
    for (int f = 0; f < 17; ++f) {
        for (int j = 0; j < kJointCount; ++j)
            EXPECT_TRUE(back->frames[f].rotations[j].isApprox(rec.frames[f].rotations[j], 1e-6f));
        EXPECT_EQ(back->frames[f].root_position, rec.frames[f].root_position);
    }
    EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
}

// Frame rates outside 1-1000 Hz are refused where they are read and where
// they are written, so no tool writes a recording the reader rejects.
TEST(Recording, RefusesAbsurdFrameRatesOnReadAndOnWrite)
{
    for (const double rate : {1e-12, 5e-324, 0.5, 1e6}) {
        Recording rec = sample_recording(3);
        rec.frame_rate = rate;
        const auto parsed = parse_recording(serialize_recording(rec), "odd.rrec");
        ASSERT_FALSE(parsed) << rate;
        EXPECT_NE(parsed.error().message.find("odd.rrec: at byte offset 16: frame rate"), std::string::npos);
        const auto path = temp_path("odd-rate.rrec");
        std::filesystem::remove(path);
        const Status written = write_recording(rec, path);
        ASSERT_FALSE(written) << rate;
        EXPECT_NE(written.error().message.find(path.string() + ": not written: "), std::string::npos)
            << written.error().message;
        EXPECT_FALSE(std::filesystem::exists(path));
    }
    // A NaN twist in a joint map ends as a NaN quaternion: refused on write too.
    Recording nan = sample_recording(2);
    nan.frames[1].rotations[3].x() = std::numeric_limits<float>::quiet_NaN();
    EXPECT_FALSE(write_recording(nan, temp_path("nan.rrec")));
}

TEST(Recording, RejectsWrongMagic)
{
    auto bytes = serialize_recording(sample_recording(2));
    bytes[0] = std::byte{'X'};
    const auto r = parse_recording(bytes, "bad.rrec");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("bad.rrec: at byte offset 0"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("magic"), std::string::npos);
}

TEST(Recording, RejectsNewerVersion)
{
    auto bytes = serialize_recording(sample_recording(2));
    poke<std::uint32_t>(bytes, 8, kRecordingVersion + 1);
    const auto r = parse_recording(bytes, "new.rrec");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("at byte offset 8"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("newer"), std::string::npos);
}

TEST(Recording, RejectsTruncationAnywhere)
{
    const auto bytes = serialize_recording(sample_recording(3));
    for (std::size_t size :
         {std::size_t{0}, std::size_t{5}, std::size_t{20}, kHeaderSize - 1, kHeaderSize + 10, bytes.size() - 1}) {
        const auto r = parse_recording(std::span(bytes).first(size), "cut.rrec");
        ASSERT_FALSE(r) << size;
        EXPECT_NE(r.error().message.find("cut.rrec: at byte offset"), std::string::npos) << r.error().message;
        EXPECT_NE(r.error().message.find("truncated"), std::string::npos) << r.error().message;
    }
}

TEST(Recording, RejectsTrailingBytesAndSizesThatDoNotAddUp)
{
    auto bytes = serialize_recording(sample_recording(3));
    auto longer = bytes;
    longer.push_back(std::byte{0});
    EXPECT_FALSE(parse_recording(longer, "long.rrec"));

    auto wrong_frame_size = bytes;
    poke<std::uint32_t>(wrong_frame_size, 32, 100);
    const auto r = parse_recording(wrong_frame_size, "size.rrec");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("at byte offset 32"), std::string::npos) << r.error().message;

    auto wrong_joints = bytes;
    poke<std::uint32_t>(wrong_joints, 28, 24);
    EXPECT_FALSE(parse_recording(wrong_joints, "joints.rrec"));

    auto huge_header = bytes;
    poke<std::uint32_t>(huge_header, 12, 1u << 30);
    EXPECT_FALSE(parse_recording(huge_header, "header.rrec"));

    auto zero_rate = bytes;
    poke<double>(zero_rate, 16, 0.0);
    EXPECT_FALSE(parse_recording(zero_rate, "rate.rrec"));
}

TEST(Recording, RejectsNaNAndInfWithTheirOffset)
{
    auto bytes = serialize_recording(sample_recording(3));
    // Frame 1, joint 2, the x component of the quaternion.
    const std::size_t at = kHeaderSize + kFrameSize + 2 * 16 + 4;
    poke<float>(bytes, at, std::numeric_limits<float>::quiet_NaN());
    auto r = parse_recording(bytes, "nan.rrec");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("at byte offset " + std::to_string(at - 4)), std::string::npos)
        << r.error().message;
    EXPECT_NE(r.error().message.find("frame 1, joint right_hip"), std::string::npos) << r.error().message;

    bytes = serialize_recording(sample_recording(3));
    const std::size_t root = kHeaderSize + 2 * kFrameSize + 22 * 16 + 8;
    poke<float>(bytes, root, std::numeric_limits<float>::infinity());
    r = parse_recording(bytes, "inf.rrec");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("frame 2: root position"), std::string::npos) << r.error().message;
}

TEST(Recording, RejectsNonUnitQuaternion)
{
    auto bytes = serialize_recording(sample_recording(1));
    poke<float>(bytes, kHeaderSize, 3.0f);
    EXPECT_FALSE(parse_recording(bytes, "norm.rrec"));
}

TEST(Recording, MissingFileIsAClearError)
{
    const auto r = read_recording(temp_path("does-not-exist.rrec"));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("does-not-exist.rrec: cannot open"), std::string::npos);
}

TEST(Recording, FailedWriteSaysWhereAndLeavesNoFile)
{
    const auto path = temp_path("no-such-dir") / "x.rrec";
    const auto status = write_recording(sample_recording(1), path);
    ASSERT_FALSE(status);
    EXPECT_NE(status.error().message.find("no-such-dir"), std::string::npos) << status.error().message;
    EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Resample, UpsamplingDoublesTheFramesAndSlerpsBetween)
{
    Recording rec;
    rec.frame_rate = 30.0;
    for (int f = 0; f < 3; ++f) {
        LocalPose pose = LocalPose::rest(Eigen::Vector3f(f * 0.3f, 1.0f, 0.0f));
        pose.rotations[16] = Eigen::Quaternionf(Eigen::AngleAxisf(f * 0.4f, Eigen::Vector3f::UnitZ()));
        rec.frames.push_back(pose);
    }
    const Recording up = resample(rec, 60.0);
    ASSERT_EQ(up.frames.size(), 5u);
    EXPECT_EQ(up.frame_rate, 60.0);
    EXPECT_TRUE(up.frames[1].root_position.isApprox(Eigen::Vector3f(0.15f, 1.0f, 0.0f)));
    const Eigen::Quaternionf mid(Eigen::AngleAxisf(0.2f, Eigen::Vector3f::UnitZ()));
    EXPECT_TRUE(up.frames[1].rotations[16].isApprox(mid, 1e-6f));
    EXPECT_TRUE(up.frames[4].rotations[16].isApprox(rec.frames[2].rotations[16], 1e-6f));
}

TEST(Resample, DownsamplingFiltersWhatWouldAlias)
{
    // 120 Hz input: a slow drift plus a 60 Hz oscillation, which at 60 Hz
    // would alias into a constant offset if merely subsampled.
    Recording rec;
    rec.frame_rate = 120.0;
    for (int f = 0; f < 241; ++f) {
        const float wobble = (f % 2 == 0) ? 0.1f : -0.1f;
        rec.frames.push_back(LocalPose::rest(Eigen::Vector3f(f / 120.0f + wobble, 1.0f, 0.0f)));
    }
    const Recording down = resample(rec, 60.0);
    ASSERT_EQ(down.frames.size(), 121u);
    for (std::size_t i = 1; i + 1 < down.frames.size(); ++i)
        EXPECT_NEAR(down.frames[i].root_position.x(), i / 60.0f, 1e-4f) << i;
    // A 30 Hz -> 60 Hz -> 30 Hz trip keeps a smooth signal.
    const Recording smooth = sample_recording(1);
    EXPECT_EQ(resample(resample(smooth, 60.0), 30.0).frames.size(), 1u);
}
