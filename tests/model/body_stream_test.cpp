// SPDX-License-Identifier: Apache-2.0
// The step chain between the model and the consumers, each mechanism on a
// scripted model whose body the test chooses: which jumps are held, how the
// stream settles onto a step, and the trackers followed at each tick.
#include "relia/model/body_stream.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

using namespace relia;
using namespace relia::model;

namespace {

constexpr std::int64_t kStepNs = 16'666'667, kTickNs = 11'111'111;  // the model's 60 Hz, a headset's 90
constexpr int kAllThree = kHeadAndHands;

// A model that shows the body its script gives for each step and input.
class ScriptedModel final : public FrameModel {
public:
    using Script = std::function<LocalPose(int step, const TrackerInput& input)>;
    explicit ScriptedModel(Script script) : script_(std::move(script)) {}
    const BodyPose& step(const TrackerInput& input) override
    {
        body_ = BodyPose::from_local(script_(steps_++, input));
        return body_;
    }
    void reset() override { steps_ = 0; }

private:
    Script script_;
    int steps_ = 0;
    BodyPose body_;
};

// Standing at `x` metres along the x axis, the left elbow bent `bend` radians.
LocalPose standing(float x, float bend = 0.0f)
{
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(x, 0.93f, 0.0f));
    pose.rotations[joints::kLeftElbow] = Eigen::Quaternionf(Eigen::AngleAxisf(bend, Eigen::Vector3f::UnitY()));
    return pose;
}

// The trackers where `pose`'s head and wrists are; the roles of `mask` valid.
TrackerInput trackers_of(const LocalPose& pose, std::uint8_t mask = kAllThree)
{
    const GlobalPose g = Skeleton().forward(pose);
    TrackerInput input;
    for (int r = 0; r < 3; ++r) input.poses[r] = g.joint(kTrackerJoint[r]);
    input.valid_mask = mask;
    return input;
}

BodyFrame at(BodyStream& stream, std::int64_t time_ns, const TrackerInput* newest = nullptr)
{
    BodyFrame frame;
    stream.body_at(time_ns, frame, newest);
    return frame;
}

float pelvis_x(const BodyFrame& frame) { return frame.body.positions[joints::kPelvis].x(); }

// A tracker back after one lost step changes what the model knows: a body
// that jumps with it is the model's answer, not an impossible motion.
TEST(BodyStream, AReturningTrackerIsNeverTooFast)
{
    ScriptedModel model([](int step, const TrackerInput& input) {
        return standing(input.valid(static_cast<int>(TrackerRole::LeftHand)) ? 0.0f : 1.0f, 0.01f * step);
    });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    int held = 0;
    for (int step = 0; step < 40; ++step) {
        const std::uint8_t mask = step % 2 ? kAllThree & ~role_bit(TrackerRole::LeftHand) : kAllThree;
        held += stream.step(trackers_of(standing(0.0f), mask), step * kStepNs).held;
    }
    EXPECT_EQ(held, 0) << "a 1 m jump each step, 60 m/s, each with a tracker lost or back";
}

// A jump (3 m, 180 m/s) with nothing the trackers did to explain it is held, at most
// kMaxHeldJumps steps, and then shown.
TEST(BodyStream, AJumpTheTrackersDoNotExplainIsHeldAtMostThreeSteps)
{
    ScriptedModel model([](int step, const TrackerInput&) { return standing(step < 10 ? 0.0f : 3.0f); });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    const TrackerInput still = trackers_of(standing(0.0f));
    int held = 0, implausible = 0;
    for (int step = 0; step < 20; ++step) {
        const StepOutcome outcome = stream.step(still, step * kStepNs);
        held += outcome.held;
        implausible += outcome.implausible;
        if (outcome.held) {
            EXPECT_FLOAT_EQ(stream.stepped().positions[joints::kPelvis].x(), 0.0f) << step;
        }
    }
    EXPECT_EQ(held, BodyStream::kMaxHeldJumps);
    EXPECT_EQ(implausible, BodyStream::kMaxHeldJumps);
    EXPECT_FLOAT_EQ(stream.stepped().positions[joints::kPelvis].x(), 3.0f) << "then it went through";
}

// The play space recentred: the trackers moved as far as the body did, so it goes through at once.
TEST(BodyStream, ARecentredPlaySpaceGoesThroughAtOnce)
{
    ScriptedModel model([](int step, const TrackerInput&) { return standing(step < 10 ? 0.0f : 5.0f); });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    for (int step = 0; step < 20; ++step) {
        const StepOutcome outcome = stream.step(trackers_of(standing(step < 10 ? 0.0f : 5.0f)), step * kStepNs);
        EXPECT_FALSE(outcome.held) << step;
    }
}

// In steady motion the stream is the motion itself: each tick between steps
// is the last step moved on by its own motion, in proportion to the time,
// once what the start (from standing still) left has settled out.
TEST(BodyStream, InSteadyMotionATickIsTheStepMovedOnByItsMotion)
{
    constexpr float kSpeed = 0.02f, kTurn = 0.03f;  // per step
    ScriptedModel model([](int step, const TrackerInput&) { return standing(kSpeed * step, kTurn * step); });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    float start_error = 0;
    for (int step = 0; step < 80; ++step) {
        stream.step(trackers_of(standing(kSpeed * step)), step * kStepNs);
        for (double ahead : {0.0, 1.0 / 3, 2.0 / 3}) {
            const BodyFrame frame = at(stream, step * kStepNs + std::llround(ahead * kStepNs));
            const float error = std::abs(pelvis_x(frame) - static_cast<float>(kSpeed * (step + ahead)));
            if (step == 2 && ahead == 0.0) start_error = error;
            if (step < 60) continue;
            EXPECT_LT(error, 1e-4f) << step << " + " << ahead;
            const float bend = Eigen::AngleAxisf(frame.body.local_rotations[joints::kLeftElbow]).angle();
            EXPECT_NEAR(bend, kTurn * (step + ahead), 1e-4f) << step << " + " << ahead;
        }
    }
    EXPECT_GT(start_error, 5e-3f) << "the start from standing still did need settling";
}

// A step that does not continue the stream's motion (it sped up) does not
// jolt it: the stream just after the step is where it was just before,
// and it reaches the new motion over kSettleSteps step periods.
TEST(BodyStream, ANewStepDoesNotJoltTheStream)
{
    ScriptedModel model(
        [](int step, const TrackerInput&) { return standing(step < 10 ? 0.01f * step : 0.1f * step - 0.9f); });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    for (int step = 0; step < 11; ++step) stream.step(trackers_of(standing(0.0f)), step * kStepNs);
    const float before = pelvis_x(at(stream, 11 * kStepNs - 1000));
    stream.step(trackers_of(standing(0.0f)), 11 * kStepNs);
    const float after = pelvis_x(at(stream, 11 * kStepNs));
    const float jolt = stream.stepped().positions[joints::kPelvis].x() - before;
    EXPECT_GT(jolt, 0.05f) << "the step is 9 cm past where the stream's motion led";
    EXPECT_NEAR(after, before, 1e-4f) << "no jump at the step";
    // Each step's ticks keep moving forward and close in on the new motion.
    float last = after;
    for (int step = 12; step < 20; ++step) {
        stream.step(trackers_of(standing(0.0f)), step * kStepNs);
        const float now = pelvis_x(at(stream, step * kStepNs));
        EXPECT_GT(now, last) << step;
        last = now;
    }
    EXPECT_NEAR(last, stream.stepped().positions[joints::kPelvis].x(), 0.01f) << "settled within a centimetre";
}

// Output at the model's own rate: every tick is a step, shown as it is.
TEST(BodyStream, AtTheModelsOwnRateEachStepIsShownAsItIs)
{
    ScriptedModel model([](int step, const TrackerInput&) { return standing(step < 10 ? 0.01f * step : 0.1f * step); });
    BodyStream stream(model, 1.0f, kStepNs, kStepNs);
    for (int step = 0; step < 20; ++step) {
        stream.step(trackers_of(standing(0.0f)), step * kStepNs);
        EXPECT_FLOAT_EQ(pelvis_x(at(stream, step * kStepNs)), stream.stepped().positions[joints::kPelvis].x()) << step;
    }
}

// The tick at a step itself, while the stream is still settling onto it:
// the head and hands are on the step's (their samples have not moved since),
// not where the settling stream has them, so the tracked joints do not
// alternate between the two from tick to tick.
TEST(BodyStream, AtAStepsOwnTickTheTrackedJointsAreTheSteps)
{
    ScriptedModel model([](int step, const TrackerInput&) { return standing(step < 10 ? 0.0f : 0.05f * (step - 9)); });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    for (int step = 0; step < 12; ++step) {
        const TrackerInput input = trackers_of(standing(step < 10 ? 0.0f : 0.05f * (step - 9)));
        stream.step(input, step * kStepNs);
        const BodyFrame settling = at(stream, step * kStepNs);
        const BodyFrame following = at(stream, step * kStepNs, &input);
        for (int joint : {joints::kHead, joints::kLeftWrist, joints::kRightWrist})
            EXPECT_LT((following.body.positions[joint] - stream.stepped().positions[joint]).norm(), 1e-4f)
                << step << " joint " << joint;
        if (step == 11) {
            EXPECT_GT((settling.body.positions[joints::kHead] - stream.stepped().positions[joints::kHead]).norm(),
                      0.01f)
                << "the stream itself is still settling";
        }
    }
}

// A tracker lost or back: the model's new body is shown at its step, not settled onto.
TEST(BodyStream, AfterATrackerIsLostTheNewStepIsShownAtOnce)
{
    ScriptedModel model([](int step, const TrackerInput&) { return standing(step < 10 ? 0.0f : 0.2f); });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    for (int step = 0; step < 11; ++step)
        stream.step(trackers_of(standing(0.0f), step < 10 ? kAllThree : role_bit(TrackerRole::Head)), step * kStepNs);
    EXPECT_FLOAT_EQ(pelvis_x(at(stream, 10 * kStepNs)), 0.2f);
}

// The head and hands at a tick are where the trackers are now: the step's
// joints moved by as much as the newest samples moved since the step; a
// tracker the step did not see is left to the prediction.
TEST(BodyStream, TheHeadAndHandsFollowTheNewestSamples)
{
    ScriptedModel model([](int, const TrackerInput&) { return standing(0.0f); });
    BodyStream stream(model, 1.0f, kStepNs, kTickNs);
    const LocalPose pose = standing(0.0f);
    for (int step = 0; step < 5; ++step)
        stream.step(trackers_of(pose, kAllThree & ~role_bit(TrackerRole::RightHand)), step * kStepNs);
    TrackerInput newest = trackers_of(pose);
    const Eigen::Vector3f moved(0.0f, 0.01f, 0.02f);
    for (int r = 0; r < 3; ++r) newest.poses[r].position += moved;
    newest.poses[static_cast<int>(TrackerRole::RightHand)].position.x() += 0.1f;
    const BodyFrame frame = at(stream, 4 * kStepNs + kStepNs / 2, &newest);
    const BodyPose& stepped = stream.stepped();
    for (int joint : {joints::kHead, joints::kLeftWrist})
        EXPECT_LT((frame.body.positions[joint] - (stepped.positions[joint] + moved)).norm(), 1e-3f) << joint;
    // The head carries the body with it, but the right wrist is not put on its tracker.
    EXPECT_LT((frame.body.positions[joints::kRightWrist] - (stepped.positions[joints::kRightWrist] + moved)).norm(),
              1e-3f);
    newest.valid_mask = 0;
    EXPECT_LT((at(stream, 4 * kStepNs + kStepNs / 2, &newest).body.positions[joints::kHead] -
               stepped.positions[joints::kHead])
                  .norm(),
              1e-4f)
        << "no newest sample: the still body as predicted";
}

}  // namespace
