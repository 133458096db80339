// SPDX-License-Identifier: Apache-2.0
// What happens to the network's body on its way to a consumer, as one chain
// that reliad's loop, `relia replay --animate` and `relia eval` all run:
//   1. the model steps at its rate (frame_rate) on each tracker input;
//   2. the body is scaled to the user's height;
//   3. a body that is not finite, or in which a joint jumped faster than a
//      person can with nothing the trackers did to explain it, is not shown:
//      the last good one is held instead, at most kMaxHeldJumps steps. A
//      tracker that came back or was lost explains any jump (the model's
//      body then rightly changes), and so does the trackers' own motion (the
//      play space recentred);
//   4. at each output tick (output_rate, e.g. a 90 Hz headset's) the body is
//      predicted to the tick's own time from the last two steps, at most one
//      step ahead. A new step does not snap the stream to it: the difference
//      between where the stream was and the new step fades out over
//      kSettleSteps step periods (smoothstep), so the stream moves on without
//      the jolt a step-by-step extrapolation shows at every step;
//   5. given the newest samples at the tick, the head and hands are then
//      moved by as much as their trackers moved since the step (the model's
//      anchoring, model/anchoring.hpp), so what the user holds is where the
//      headset and controllers are now, not where the prediction put them.
// BodyFrame is the body every output consumes; the shared-memory frame
// (relia_client.h) is packed from it by the publisher alone.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/anchoring.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/model/tracker_input.hpp"

#include <array>
#include <cstdint>

namespace relia::model {

struct BodyFrame {
    // World, user size, global rotations as well as local ones; body.predicted:
    // no tracker measured this step, so the body is the model's own prediction.
    BodyPose body;
    std::array<RigidPose, kTrackerRoleCount> trackers{};  // what the model saw; the identity where not valid
    std::uint8_t validity_mask = 0;                       // bit r: the tracker of role r was valid
    float confidence = 0;                                 // valid trackers / configured trackers
    bool held = false;                                    // the model's output was not shown: an earlier body is
    std::int64_t time_ns = 0;                             // the tick the body shows (CLOCK_MONOTONIC)
    std::int64_t sample_time_ns = 0;                      // the oldest sample the model used
    std::int64_t publish_time_ns = 0;
};

// The outcome of one step, for the loop's counters.
struct StepOutcome {
    bool held = false;                     // not shown: not finite, or too fast
    bool implausible = false;              // of those, a joint moved faster than kMaxJointSpeed
    const BodyPose* model_body = nullptr;  // the model's own body this step, unscaled; valid until the next step
};

class BodyStream {
public:
    // No joint of a person moves faster than this (a fast punch's fist is
    // about 10 m/s); such a body is held, at most kMaxHeldJumps steps in a
    // row, so that a jump the trackers do not show still goes through.
    static constexpr double kMaxJointSpeed = 30.0;  // m/s
    static constexpr int kMaxHeldJumps = 3;
    // How many step periods the stream takes to settle onto a new step
    // (3: 1.27x the truth's jitter at 90 Hz on Bandai standard, 1: 1.86x,
    // for 0.01 cm of MPJPE). After a tracker came back or was lost the new
    // step is shown at once: the model's body changed for a reason, and
    // settling slowly onto it measured worse (docs/animator.md).
    static constexpr float kSettleSteps = 3.0f;

    // `model` outlives the stream; `scale` is user height / the model's
    // mean-shape height; the model steps every `step_period_ns` and the
    // output ticks every `output_period_ns`. Output no faster than the steps
    // shows each step as it is (nothing falls between steps to settle).
    BodyStream(FrameModel& model, float scale, std::int64_t step_period_ns, std::int64_t output_period_ns);

    // Steps 1-3 on one input (model size) at `step_time_ns`. Allocates nothing.
    StepOutcome step(const TrackerInput& input, std::int64_t step_time_ns);
    // Steps 4-5: the body, its flags and the time it shows at
    // `output_time_ns` into `frame` (the rest of `frame` is left as it is).
    // `newest`: the newest samples at that time (model size, as the step's
    // input), or none. Allocates nothing.
    void body_at(std::int64_t output_time_ns, BodyFrame& frame, const TrackerInput* newest = nullptr);

    // The body of the last step as step 3 left it (user size): what the
    // stream settles onto.
    const BodyPose& stepped() const { return stepped_; }

    // Forget the motion so far; the model too.
    void reset();

private:
    bool too_fast(const BodyPose& body, const TrackerInput& input, std::int64_t step_time_ns) const;
    void show(const BodyPose& body);
    // The local pose (rotations, root) the stream shows at `time_ns`: the
    // last step moved on by its motion (previous_ to stepped_, none when
    // there is none) up to one step ahead, and what is left of the settling.
    void local_at(std::int64_t time_ns, LocalPose& out) const;
    // The tracked joints of `body` moved by their trackers' motion from the
    // step's input to `newest`.
    void follow_trackers(const TrackerInput& newest, BodyPose& body);

    FrameModel& model_;
    float scale_;
    std::int64_t step_period_ns_;
    bool settles_;       // ticks fall between steps
    Skeleton skeleton_;  // the user's (scaled), for predicted bodies
    Anchoring anchoring_;

    BodyPose stepped_, previous_;
    TrackerInput step_input_;  // what the last step saw
    bool stepped_held_ = false;
    bool have_body_ = false;    // stepped_ holds a good body to fall back on
    bool can_predict_ = false;  // stepped_ and previous_ are consecutive good bodies
    std::int64_t step_time_ns_ = 0, previous_step_time_ns_ = 0, last_body_time_ns_ = 0;
    int held_jumps_ = 0;  // steps in a row held as too fast
    // Where the stream was when the last step came, against that step: what settles out.
    std::array<Eigen::Quaternionf, kJointCount> settle_rotations_;
    Eigen::Vector3f settle_root_ = Eigen::Vector3f::Zero();
    float settle_steps_ = kSettleSteps;  // this step's: none after a change of the valid trackers
    LocalPose predicted_local_;
    GlobalPose predicted_global_;
};

}  // namespace relia::model
