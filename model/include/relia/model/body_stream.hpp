// SPDX-License-Identifier: Apache-2.0
// What happens to the network's body on its way to a consumer, as one chain
// that reliad's loop and `relia eval` both run:
//   1. the model steps at its rate (frame_rate) on each tracker input;
//   2. the body is scaled to the user's height;
//   3. a body that is not finite, or in which a joint moved faster than a
//      person can, is not shown: the last good one is held instead;
//   4. at each output tick (output_rate, e.g. a 90 Hz headset's) the last
//      step's body is predicted to the tick's own time from the last two
//      steps, never past one step period.
// BodyFrame is the body every output consumes; the shared-memory frame
// (relia_client.h) is packed from it by the publisher alone.
#pragma once

#include "relia/core/skeleton.hpp"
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
    // row, so that a real jump (the user recentred the play space) goes through.
    static constexpr double kMaxJointSpeed = 30.0;  // m/s
    static constexpr int kMaxHeldJumps = 3;

    // `model` outlives the stream; `scale` is user height / the model's
    // mean-shape height; the model steps every `step_period_ns`.
    BodyStream(FrameModel& model, float scale, std::int64_t step_period_ns);

    // Steps 1-3 on one input at `step_time_ns`. Allocates nothing.
    StepOutcome step(const TrackerInput& input, std::int64_t step_time_ns);
    // Step 4: the body, its flags and the time it shows at `output_time_ns`
    // into `frame` (the rest of `frame` is left as it is). Allocates nothing.
    void body_at(std::int64_t output_time_ns, BodyFrame& frame);

    // Forget the motion so far; the model too.
    void reset();

private:
    bool too_fast(const BodyPose& body, std::int64_t step_time_ns) const;
    void show(const BodyPose& body);
    // `out` = stepped_ moved on by `ahead` of the last step's motion
    // (previous_ to stepped_): rotations extrapolated on the sphere, the
    // positions by forward kinematics from them.
    void predict(float ahead, BodyPose& out);

    FrameModel& model_;
    float scale_;
    std::int64_t step_period_ns_;
    Skeleton skeleton_;  // the user's (scaled), for predicted bodies

    BodyPose stepped_, previous_;
    bool stepped_held_ = false;
    bool have_body_ = false;    // stepped_ holds a good body to fall back on
    bool can_predict_ = false;  // stepped_ and previous_ are consecutive good bodies
    std::int64_t step_time_ns_ = 0, previous_step_time_ns_ = 0, last_body_time_ns_ = 0;
    int held_jumps_ = 0;  // steps in a row held as too fast
    LocalPose predicted_local_;
    GlobalPose predicted_global_;
};

}  // namespace relia::model
