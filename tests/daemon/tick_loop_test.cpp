// SPDX-License-Identifier: Apache-2.0
// The loop with the shipped model, a real publisher and a reader: what
// drivers hand over is checked before the model sees it, and nothing
// non-finite reaches the output.
#include "relia/daemon/tick_loop.hpp"
#include "relia/daemon/source_thread.hpp"
#include "relia/eval/evaluation.hpp"
#include "relia/model/weights.hpp"
#include "relia/replay/recording.hpp"
#include "relia/replay/replay_source.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unistd.h>

namespace relia::daemon {
namespace {

struct LoopFixture {
    explicit LoopFixture(DaemonConfig config = default_config())
        : config_(std::move(config)),
          publisher_(make_publisher(config_)),
          loop_(animator_for(config_), config_, *publisher_, inputs_, stats_)
    {
        relia_open(&client_, config_.output.name.c_str());
    }
    ~LoopFixture() { relia_close(&client_); }

    // The shipped model, as the service sets it up for `config`.
    static model::Animator animator_for(const DaemonConfig& config)
    {
        model::Animator animator = *model::Animator::load(model::default_weights_path());
        animator.set_grounding(config.grounding);
        return animator;
    }

    static Result<Publisher> make_publisher(DaemonConfig& config)
    {
        static int counter = 0;
        config.output.name = "relia-loop-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
        return Publisher::create(config.output, config.frame_rate, config.configured_mask());
    }

    relia_frame read_after_publish(std::int64_t time_ns)
    {
        loop_.publish(time_ns);
        relia_frame frame;
        EXPECT_EQ(relia_read_latest(&client_, &frame), RELIA_OK);
        return frame;
    }

    relia_frame tick(std::int64_t time_ns)
    {
        loop_.tick(time_ns);
        relia_frame frame;
        EXPECT_EQ(relia_read_latest(&client_, &frame), RELIA_OK);
        return frame;
    }

    // The recording's own tracker poses at frame `index`.
    void feed_recording_frame(std::size_t index, std::int64_t time_ns)
    {
        static const replay::Recording recording = *replay::read_recording(replay::default_recording_path());
        GlobalPose global;
        Skeleton().forward(recording.frames[index], global);
        for (int r = 0; r < 3; ++r) inputs_[r].publish({{global.joint(kTrackerJoint[r]), kTrackerValid}, time_ns});
    }

    DaemonConfig config_;
    TrackerInputs inputs_;
    LoopStats stats_;
    Result<Publisher> publisher_;
    TickLoop loop_;
    relia_client client_;
};

bool all_finite(const relia_frame& frame)
{
    const float* values = &frame.trackers[0].position[0];
    const float* end = &frame.root_translation[0] + 3;
    for (; values != end; ++values)
        if (!std::isfinite(*values)) return false;
    return true;
}

TEST(TickLoop, PublishesTheBodyOfValidTrackers)
{
    LoopFixture f;
    relia_frame frame{};
    for (std::size_t i = 0; i < 30; ++i) {
        f.feed_recording_frame(i, 1000 + static_cast<std::int64_t>(i));
        frame = f.tick(5000 + static_cast<std::int64_t>(i));
    }
    EXPECT_EQ(frame.validity_mask, 0b111u);
    EXPECT_FLOAT_EQ(frame.confidence, 1.0f);
    EXPECT_EQ(frame.flags & (RELIA_FRAME_PREDICTED | RELIA_FRAME_HELD), 0u);
    EXPECT_EQ(frame.frame_number, 30u);
    EXPECT_EQ(frame.sample_time_ns, 1029);
    EXPECT_EQ(frame.tick_time_ns, 5029);
    EXPECT_GE(frame.publish_time_ns, frame.tick_time_ns);
    EXPECT_TRUE(all_finite(frame));
    // The body's head is near the head tracker, its pelvis about a metre up.
    const Eigen::Vector3f head(frame.positions[15]), tracker(frame.trackers[0].position);
    EXPECT_LT((head - tracker).norm(), 0.1f);
    EXPECT_GT(frame.root_translation[1], 0.7f);
    EXPECT_EQ(f.stats_.ticks.load(), 30u);
}

TEST(TickLoop, ASampleStaysValidForItsWindowAndNoLonger)
{
    LoopFixture f;
    constexpr std::int64_t kWindow = 25'000'000;
    GlobalPose global;
    Skeleton().forward(LocalPose::rest(Eigen::Vector3f(0.0f, 0.95f, 0.0f)), global);
    for (int r = 0; r < 3; ++r) f.inputs_[r].publish({{global.joint(kTrackerJoint[r]), kTrackerValid}, 10, kWindow});
    EXPECT_EQ(f.tick(20).validity_mask, 0b111u);
    // Nothing new since, but within its window: a tick that comes before the
    // device's next sample (clocks that beat) keeps the tracker.
    const relia_frame kept = f.tick(10 + kWindow);
    EXPECT_EQ(kept.validity_mask, 0b111u);
    EXPECT_EQ(kept.sample_time_ns, 10) << "the sample's own time, not the tick's";
    // Past its window the device is silent: lost, whatever came before.
    const relia_frame stale = f.tick(10 + kWindow + 1);
    EXPECT_EQ(stale.validity_mask, 0u);
    EXPECT_EQ(stale.flags & (RELIA_FRAME_PREDICTED | RELIA_FRAME_HELD), RELIA_FRAME_PREDICTED);
    EXPECT_EQ(stale.sample_time_ns, 10 + kWindow + 1) << "no sample: the tick's own time";
    EXPECT_EQ(stale.trackers[0].position[1], 0.0f) << "a lost tracker carries no pose";
    EXPECT_TRUE(all_finite(stale));
    // Each role ages on its own: a fresh head alone is the only valid one.
    f.inputs_[0].publish({{global.joint(kTrackerJoint[0]), kTrackerValid}, 100'000'000, kWindow});
    EXPECT_EQ(f.tick(100'000'000 + kWindow).validity_mask, 0b001u);
    // An invalid sample is lost at once, within any window.
    f.inputs_[0].publish({{global.joint(kTrackerJoint[0]), 0}, 100'000'001, kWindow});
    EXPECT_EQ(f.tick(100'000'002).validity_mask, 0u);
}

TEST(TickLoop, NaNAndAbsurdPosesNeverReachTheModelOrTheOutput)
{
    LoopFixture f;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int i = 0; i < 20; ++i) {
        f.feed_recording_frame(static_cast<std::size_t>(i), i);
        RigidPose poisoned;
        poisoned.position = Eigen::Vector3f(nan, 1.6f, 0.0f);
        f.inputs_[0].publish({{poisoned, kTrackerValid}, i});  // head: NaN
        RigidPose far;
        far.position = Eigen::Vector3f(100.0f, 1.0f, 0.0f);
        f.inputs_[1].publish({{far, kTrackerValid}, i});  // left hand: 100 m away
        const relia_frame frame = f.tick(100 + i);
        ASSERT_EQ(frame.validity_mask, 0b100u) << "frame " << i;
        ASSERT_TRUE(all_finite(frame)) << "frame " << i;
    }
    EXPECT_EQ(f.stats_.refused_total(0), 20u);
    EXPECT_EQ(f.stats_.refused_total(1), 20u);
    EXPECT_EQ(f.stats_.refused_total(2), 0u);
    // By cause, as the STATUS line and the shared memory give them.
    EXPECT_EQ(f.stats_.describe_refusals(), "head 20 not finite, left_hand 20 too far");
    std::uint64_t refused[RELIA_TRACKER_COUNT][RELIA_REFUSAL_CAUSES];
    ASSERT_EQ(relia_read_refusals(&f.client_, refused), RELIA_OK);
    EXPECT_EQ(refused[0][RELIA_REFUSED_NOT_FINITE], 20u);
    EXPECT_EQ(refused[1][RELIA_REFUSED_TOO_FAR], 20u);
    EXPECT_EQ(refused[2][RELIA_REFUSED_TOO_FAR], 0u);
}

TEST(TickLoop, OffsetsAndHeightApply)
{
    DaemonConfig config = default_config();
    config.height = 2.0f * Skeleton::kMeanShapeHeight;  // a giant: the model sees half-size trackers
    config.roles[0]->offset.position = Eigen::Vector3f(0, 0, 0.1f);
    LoopFixture f(config);
    relia_frame frame{};
    RigidPose head;
    head.position = Eigen::Vector3f(0, 3.0f, 0);
    head.orientation = Eigen::Quaternionf(Eigen::AngleAxisf(static_cast<float>(M_PI / 2), Eigen::Vector3f::UnitY()));
    for (int i = 0; i < 30; ++i) {
        f.inputs_[0].publish({{head, kTrackerValid}, i});
        frame = f.tick(i);
    }
    // +z in the device frame turned 90 degrees about y is +x.
    EXPECT_NEAR(frame.trackers[0].position[0], 0.1f, 1e-6f);
    EXPECT_NEAR(frame.trackers[0].position[1], 3.0f, 1e-6f);
    EXPECT_NEAR(frame.trackers[0].position[2], 0.0f, 1e-6f);
    // The body is twice the mean shape: its head is near the 3 m tracker.
    EXPECT_NEAR(frame.positions[15][1], 3.0f, 0.25f);
}

// One data path: `relia eval` (through the replay driver) and the daemon's
// loop give the model the same input for the same samples, with offsets on
// every role, a pelvis, a user height and lost trackers.
TEST(TickLoop, EvaluationStreamsExactlyWhatTheLoopFeeds)
{
    DaemonConfig config = default_config();
    config.height = 1.85f;
    config.roles[0]->offset.position = Eigen::Vector3f(0, -0.08f, -0.1f);
    config.roles[1]->offset.orientation = Eigen::Quaternionf(Eigen::AngleAxisf(0.4f, Eigen::Vector3f::UnitX()));
    config.roles[2]->offset = {Eigen::Vector3f(0.02f, 0, 0.05f),
                               Eigen::Quaternionf(Eigen::AngleAxisf(-0.3f, Eigen::Vector3f::UnitZ()))};
    config.roles[3] = config.roles[0];
    config.roles[3]->sensor = TrackerRole::Pelvis;
    config.roles[3]->offset.position = Eigen::Vector3f(0, 0.05f, 0);
    LoopFixture f(config);

    replay::Recording sample = *replay::read_recording(replay::default_recording_path());
    sample.frames.resize(120);
    const std::vector<eval::TestRecording> set = eval::prepare_recordings({sample}, {"sample"});
    const replay::LossSpec loss{replay::LossSpec::Kind::Instantaneous, 0.3, 0, 80};
    std::vector<std::size_t> shown;
    const model::InputStage stage(config.input_calibration());
    const std::vector<model::TrackerInput> streamed = eval::stream_inputs(set[0], loss, 5, false, stage, shown);
    ASSERT_EQ(streamed.size(), sample.frames.size());

    // The same frames, as the replay driver hands them to a source thread.
    replay::ReplayOptions options;
    options.pacing = replay::Pacing::AsFastAsPossible;
    options.loss = loss;
    options.seed = 5;
    replay::ReplaySource source(set[0].recording, options);
    TrackerFrame frame;
    int lost = 0;
    for (std::size_t n = 0; n < streamed.size(); ++n) {
        ASSERT_EQ(source.poll(frame, std::chrono::nanoseconds(0)), PollResult::Frame);
        for (int r = 0; r < kTrackerRoleCount; ++r) f.inputs_[r].publish({frame.trackers[r], frame.timestamp_ns});
        f.tick(static_cast<std::int64_t>(n));
        const model::TrackerInput& fed = f.loop_.last_input();
        ASSERT_EQ(fed.valid_mask, streamed[n].valid_mask) << "frame " << n;
        lost += fed.valid_mask != kAllRoles;
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            if (!fed.valid(r)) continue;
            EXPECT_LT((fed.poses[r].position - streamed[n].poses[r].position).norm(), 1e-6f) << "frame " << n;
            EXPECT_GT(std::abs(fed.poses[r].orientation.dot(streamed[n].poses[r].orientation)), 1.0f - 1e-6f);
        }
    }
    EXPECT_GT(lost, 10) << "the loss reached both paths";
    // And the offsets and height did apply: the input is not the raw recording.
    const GlobalPose truth = Skeleton().forward(sample.frames[0]);
    EXPECT_GT((streamed[0].poses[0].position - truth.positions[kTrackerJoint[0]]).norm(), 0.05f);
}

// The play space recentred: every tracker 5 m to the side from one tick to
// the next (300 m/s). The trackers explain the jump, so nothing is held and
// the body is there at once (model/body_stream.hpp; the hold of a jump the
// trackers do not explain is tested on a scripted model there).
TEST(TickLoop, ARecentredPlaySpaceGoesThroughAtOnce)
{
    LoopFixture f;
    relia_frame frame{};
    std::int64_t t = 0;
    const std::int64_t period = f.loop_.period_ns();
    for (int i = 0; i < 60; ++i) {
        f.feed_recording_frame(0, t);
        frame = f.tick(t += period);
    }
    ASSERT_EQ(frame.flags & RELIA_FRAME_HELD, 0u);
    const GlobalPose truth = Skeleton().forward(LocalPose::rest(Eigen::Vector3f(5.0f, 0.95f, 0.0f)));
    for (int i = 0; i < 3; ++i) {
        for (int r = 0; r < 3; ++r) f.inputs_[r].publish({{truth.joint(kTrackerJoint[r]), kTrackerValid}, t});
        frame = f.tick(t += period);
        EXPECT_EQ(frame.flags & RELIA_FRAME_HELD, 0u) << i;
    }
    EXPECT_EQ(f.stats_.implausible_frames.load(), 0u);
    EXPECT_GT(frame.positions[15][0], 4.0f) << "the body went with the trackers";
}

// Standing still, both feet stand on the floor, and readers see it in the
// frame's flags (ABI 1.5) and the contact probabilities (1.6); with the
// grounding off nothing plants.
TEST(TickLoop, AStandingBodysFeetArePublishedPlanted)
{
    for (bool grounding : {true, false}) {
        DaemonConfig config = default_config();
        config.grounding = grounding;
        LoopFixture f(config);
        relia_frame frame{};
        std::int64_t t = 0;
        for (int i = 0; i < 60; ++i) {
            f.feed_recording_frame(0, t);
            frame = f.tick(t += f.loop_.period_ns());
        }
        const std::uint32_t both = RELIA_FRAME_LEFT_FOOT_PLANTED | RELIA_FRAME_RIGHT_FOOT_PLANTED;
        EXPECT_EQ(frame.flags & both, grounding ? both : 0u) << "grounding " << grounding;
        EXPECT_GE(f.client_.header->abi_minor, 6u);
        // The shipped model's contact head says both feet stand (ABI 1.6), grounding or not.
        ASSERT_NE(frame.flags & RELIA_FRAME_CONTACT_PROBABILITY, 0u);
        for (int foot : {RELIA_LEFT_FOOT, RELIA_RIGHT_FOOT})
            EXPECT_GT(frame.contact_probability[foot], RELIA_CONTACT_PROBABILITY_ONE / 2) << foot;
    }
}

TEST(TickLoop, AnOverrunIsCountedAndTheDeadlinesRebased)
{
    LoopFixture f;
    std::atomic<bool> stop{false};
    // The first deadline is ten periods in the past: that tick overran.
    const std::int64_t start = monotonic_now_ns() - 10 * f.loop_.period_ns();
    std::thread loop([&] { f.loop_.run(start, stop); });
    while (f.stats_.ticks.load() < 4) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    stop = true;
    loop.join();
    EXPECT_GE(f.stats_.overruns.load(), 1u);
    EXPECT_EQ(f.client_.header->overruns, f.stats_.overruns.load()) << "visible to readers";
    relia_frame last;
    ASSERT_EQ(relia_read_latest(&f.client_, &last), RELIA_OK);
    EXPECT_GT(last.tick_time_ns, start + 9 * f.loop_.period_ns()) << "re-based on now, no catching up";
}

// At a headset's 90 Hz over the model's 60: a frame between steps is the
// body at its own time, moved on from the step by the step's own motion
// (the mechanism is tested on a scripted model in model/body_stream_test),
// its bones their length, and the head on a sample that came after the step.
TEST(TickLoop, AtAHeadsetRateFramesBetweenStepsArePredictedToTheirOwnTime)
{
    DaemonConfig config = default_config();
    config.output_rate = 90;
    LoopFixture f(config);
    EXPECT_EQ(f.loop_.output_period_ns(), 11'111'111);
    const std::int64_t step = f.loop_.period_ns();
    relia_frame stepped{}, between{};
    for (std::size_t i = 0; i < 40; ++i) {
        const std::int64_t t = 1'000'000'000 + static_cast<std::int64_t>(i) * step;
        f.feed_recording_frame(i, t);
        f.loop_.step(t);
        stepped = f.read_after_publish(t);
        between = f.read_after_publish(t + step / 2);
        ASSERT_TRUE(all_finite(between)) << "frame " << i;
        ASSERT_EQ(between.tick_time_ns, t + step / 2) << "frame " << i;
        ASSERT_EQ(between.sample_time_ns, stepped.sample_time_ns) << "the step's own samples";
    }
    ASSERT_EQ(stepped.flags & RELIA_FRAME_HELD, 0u);
    const auto position = [](const relia_frame& frame, int j) {
        return Eigen::Vector3f(frame.positions[j][0], frame.positions[j][1], frame.positions[j][2]);
    };
    // Half a step on, the stream has moved on from where it was at the step.
    float moved = 0;
    for (int j = 0; j < kJointCount; ++j) moved = std::max(moved, (position(between, j) - position(stepped, j)).norm());
    EXPECT_GT(moved, 1e-4f) << "the recording moves, so the tick is not the step's body";
    // The positions are forward kinematics of the predicted rotations: the bones keep their length.
    for (int j = 1; j < kJointCount; ++j)
        EXPECT_NEAR((position(between, j) - position(between, kParents[j])).norm(),
                    (position(stepped, j) - position(stepped, kParents[j])).norm(), 1e-3)
            << "joint " << j;
    // A head sample 2 cm higher after the step: the published head follows it.
    const relia_frame still = f.read_after_publish(1'000'000'000 + 39 * step + step / 2);
    GlobalPose global;
    static const replay::Recording recording = *replay::read_recording(replay::default_recording_path());
    Skeleton().forward(recording.frames[39], global);
    RigidPose head = global.joint(kTrackerJoint[0]);
    head.position.y() += 0.02f;
    f.inputs_[0].publish({{head, kTrackerValid}, 1'000'000'000 + 39 * step + step / 3});
    const relia_frame followed = f.read_after_publish(1'000'000'000 + 39 * step + step / 2);
    EXPECT_NEAR(followed.positions[joints::kHead][1] - still.positions[joints::kHead][1], 0.02f, 1e-3f);
}

// A driver that yields NaN heads, far-away hands and good right hands, on
// its own thread: the full path from a source to the output.
class PoisonSource final : public TrackerSource {
public:
    PollResult poll(TrackerFrame& frame, std::chrono::nanoseconds) override
    {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        frame.timestamp_ns = monotonic_now_ns();
        frame.sequence = next_++;
        const float nan = std::numeric_limits<float>::quiet_NaN();
        frame[TrackerRole::Head] = {{Eigen::Vector3f(0, nan, 0), Eigen::Quaternionf::Identity()}, kTrackerValid};
        frame[TrackerRole::LeftHand] = {{Eigen::Vector3f(0, 1, 0), Eigen::Quaternionf(nan, 0, 0, 0)}, kTrackerValid};
        frame[TrackerRole::RightHand] = {{Eigen::Vector3f(-0.3f, 1.0f, 0.2f), Eigen::Quaternionf::Identity()},
                                         kTrackerValid};
        return PollResult::Frame;
    }
    DeviceStatus status() const override { return {}; }
    std::string_view name() const override { return "poison"; }

private:
    std::uint64_t next_ = 0;
};

TEST(TickLoop, ANaNProducingDriverNeverReachesTheOutput)
{
    LoopFixture f;
    SourceThread source(std::make_unique<PoisonSource>(), kHeadAndHands, f.inputs_);
    source.start();
    std::atomic<bool> stop{false};
    std::thread loop([&] { f.loop_.run(monotonic_now_ns(), stop); });
    std::uint64_t seen = 0, right_valid = 0;
    relia_frame frame;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
    while (std::chrono::steady_clock::now() < until) {
        if (relia_read_latest(&f.client_, &frame) != RELIA_OK || frame.frame_number == seen) continue;
        seen = frame.frame_number;
        ASSERT_TRUE(all_finite(frame));
        ASSERT_EQ(frame.validity_mask & 0b011u, 0u);
        right_valid += (frame.validity_mask >> 2) & 1u;
    }
    stop = true;
    loop.join();
    EXPECT_GT(seen, 10u);
    EXPECT_GT(right_valid, 0u);
    EXPECT_GT(f.stats_.refused_total(0), 0u);
    EXPECT_GT(f.stats_.refused_total(1), 0u);
}

}  // namespace
}  // namespace relia::daemon
