// SPDX-License-Identifier: Apache-2.0
#include "relia/replay/replay_source.hpp"

#include <gtest/gtest.h>

using namespace relia;
using namespace relia::replay;

namespace {

Recording walking(int frames, double rate = 60.0)
{
    Recording rec;
    rec.frame_rate = rate;
    rec.provenance = "synthetic walk";
    for (int f = 0; f < frames; ++f) {
        LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.0f, 0.95f, 0.01f * f));
        pose.rotations[16] = Eigen::Quaternionf(Eigen::AngleAxisf(-1.2f + 0.01f * f, Eigen::Vector3f::UnitZ()));
        rec.frames.push_back(pose);
    }
    return rec;
}

}  // namespace

TEST(ReplaySource, YieldsForwardKinematicsTrackerPosesThenFinishes)
{
    const Recording rec = walking(10);
    ReplaySource source(rec, {Pacing::AsFastAsPossible, false, {}, 1, true});
    const Skeleton skeleton;
    TrackerFrame frame;
    std::int64_t previous = 0;
    for (int f = 0; f < 10; ++f) {
        ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(0)), PollResult::Frame);
        EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(f));
        EXPECT_EQ(frame.validity_mask(), 0x0F);
        const GlobalPose g = skeleton.forward(rec.frames[f]);
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            EXPECT_TRUE(frame.trackers[r].pose.position.isApprox(g.positions[kTrackerJoint[r]]));
            EXPECT_TRUE(frame.trackers[r].pose.orientation.isApprox(g.rotations[kTrackerJoint[r]]));
        }
        if (f > 0) {
            EXPECT_NEAR(static_cast<double>(frame.timestamp_ns - previous), 1e9 / 60.0, 1.0);
        }
        previous = frame.timestamp_ns;
    }
    EXPECT_EQ(source.poll(frame, std::chrono::milliseconds(0)), PollResult::Finished);
    EXPECT_EQ(source.status().state, DeviceState::Finished);
}

TEST(ReplaySource, ThreeTrackerSetupNeverReportsAPelvis)
{
    ReplaySource source(walking(3), {Pacing::AsFastAsPossible, false, {}, 1, false});
    TrackerFrame frame;
    ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(0)), PollResult::Frame);
    EXPECT_EQ(frame.validity_mask(), 0x07);
    EXPECT_FALSE(frame[TrackerRole::Pelvis].valid());
}

// The replay places recorded trackers into role slots once, as a device's
// Placement places its sensors: here the recording's right hand feeds the
// left-hand role and its pelvis the head role.
TEST(ReplaySource, PlacesRecordedTrackersIntoTheirRoles)
{
    const Recording rec = walking(3);
    ReplayOptions options{Pacing::AsFastAsPossible, false, {}, 1, true};
    options.tracker_of_role[static_cast<int>(TrackerRole::LeftHand)] = TrackerRole::RightHand;
    options.tracker_of_role[static_cast<int>(TrackerRole::Head)] = TrackerRole::Pelvis;
    ReplaySource source(rec, options);
    TrackerFrame frame;
    ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(0)), PollResult::Frame);
    const GlobalPose g = Skeleton().forward(rec.frames[0]);
    const auto joint = [](TrackerRole role) { return kTrackerJoint[static_cast<int>(role)]; };
    EXPECT_TRUE(frame[TrackerRole::LeftHand].pose.position.isApprox(g.positions[joint(TrackerRole::RightHand)]));
    EXPECT_TRUE(frame[TrackerRole::Head].pose.position.isApprox(g.positions[joint(TrackerRole::Pelvis)]));
    EXPECT_TRUE(frame[TrackerRole::RightHand].pose.position.isApprox(g.positions[joint(TrackerRole::RightHand)]));
}

TEST(ReplaySource, LoopsAndMarksInjectedLosses)
{
    ReplayOptions options{Pacing::AsFastAsPossible, true, {LossSpec::Kind::Prolonged, 0.0, 20, 80}, 1, false};
    ReplaySource source(walking(50), options);
    TrackerFrame frame;
    for (int f = 0; f < 160; ++f) {
        ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(0)), PollResult::Frame);
        EXPECT_EQ(source.recording_frame(frame.sequence), static_cast<std::size_t>(f % 50));
        const bool lost = f % 80 >= 60;
        EXPECT_EQ(frame.validity_mask(), lost ? 0 : 0x07) << f;
        if (lost) {
            EXPECT_EQ(frame[TrackerRole::Head].pose.position, Eigen::Vector3f::Zero());
        }
    }
    EXPECT_EQ(source.status().state, DeviceState::Connected);
}

TEST(ReplaySource, RewindReplaysTheSameLosses)
{
    ReplayOptions options{Pacing::AsFastAsPossible, false, {LossSpec::Kind::Instantaneous, 0.5, 0, 80}, 3, false};
    ReplaySource source(walking(40), options);
    TrackerFrame frame;
    std::vector<std::uint8_t> first, second;
    while (source.poll(frame, std::chrono::milliseconds(0)) == PollResult::Frame)
        first.push_back(frame.validity_mask());
    source.rewind();
    while (source.poll(frame, std::chrono::milliseconds(0)) == PollResult::Frame)
        second.push_back(frame.validity_mask());
    EXPECT_EQ(first.size(), 40u);
    EXPECT_EQ(first, second);
}

TEST(ReplaySource, RealTimePacingTimesOutBeforeTheNextFrameIsDue)
{
    // At 2 Hz the second frame is due 500 ms after the first: a 1 ms poll
    // must come back empty rather than deliver it early.
    ReplaySource source(walking(3, 2.0), {Pacing::RealTime, false, {}, 1, false});
    TrackerFrame frame;
    ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(0)), PollResult::Frame);
    const std::int64_t first = frame.timestamp_ns;
    EXPECT_EQ(source.poll(frame, std::chrono::milliseconds(1)), PollResult::Timeout);
    ASSERT_EQ(source.poll(frame, std::chrono::seconds(2)), PollResult::Frame);
    EXPECT_EQ(frame.timestamp_ns - first, 500'000'000);
    EXPECT_GE(monotonic_now_ns(), frame.timestamp_ns);
}

TEST(ReplaySource, BundledSampleRecordingPlays)
{
    auto rec = read_recording(RELIA_SAMPLE_RECORDING);
    ASSERT_TRUE(rec) << rec.error().message;
    EXPECT_EQ(rec->frame_rate, kModelFrameRate);
    EXPECT_GT(rec->duration_s(), 5.0);
    EXPECT_NE(rec->licence.find("CC BY-NC 4.0"), std::string::npos);
    ReplaySource source(std::move(*rec), {Pacing::AsFastAsPossible, false, {}, 1, false});
    TrackerFrame frame;
    ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(0)), PollResult::Frame);
    // A standing adult: head between 1.3 and 1.8 m, hands below it.
    const float head = frame[TrackerRole::Head].pose.position.y();
    EXPECT_GT(head, 1.3f);
    EXPECT_LT(head, 1.8f);
    EXPECT_LT(frame[TrackerRole::LeftHand].pose.position.y(), head);
}
