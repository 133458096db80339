// The fixed-rate loop: each step takes the newest sample of every tracker,
// rejects bad ones and runs the animator at the model's rate (frame_rate);
// each output tick publishes the body at the output rate (output_rate, e.g. a
// 90 Hz headset's), predicted to the tick's own time from the last two steps.
// At one rate every tick is a step and publishes the step's body as it is.
// It never allocates, never blocks on a driver or a consumer, and never
// publishes NaN.
#pragma once

#include "relia/daemon/config.hpp"
#include "relia/daemon/frame_output.hpp"
#include "relia/daemon/latest_value.hpp"
#include "relia/daemon/publisher.hpp"
#include "relia/daemon/sample_window.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/tracker_input.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace relia::daemon {

// What a driver thread hands to the loop for one tracker role.
struct TrackerReading {
    TrackerSample sample;           // world frame, with the driver's validity
    std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC, when measured
    // Good for the loop until timestamp_ns + this: the source's SampleWindow
    // (by default the window of a device whose rate is not known yet).
    std::int64_t valid_for_ns = SampleWindow::kLongestPeriodNs;

    // Valid, and measured no longer than its window before `now_ns`.
    bool fresh_at(std::int64_t now_ns) const { return sample.valid() && now_ns - timestamp_ns <= valid_for_ns; }
};

using TrackerInputs = std::array<LatestValue<TrackerReading>, kTrackerRoleCount>;

// Counters the loop updates and the supervisor reads.
struct LoopStats {
    std::atomic<std::uint64_t> ticks{0};
    std::atomic<std::uint64_t> overruns{0};
    std::atomic<std::uint64_t> implausible_frames{0};  // of those, a joint moved faster than a person can
    std::atomic<std::uint64_t> held_frames{0};         // the model's output was not finite, or implausible
    // Samples the input stage refused, per role and cause (Refusal after None).
    std::array<std::array<std::atomic<std::uint64_t>, kRefusalCauses>, kTrackerRoleCount> refused{};
    std::uint64_t refused_total(int role) const;
    // "head 120 too far, ..." as RefusalCounts says it; empty when none.
    std::string describe_refusals() const;
    std::atomic<std::uint32_t> last_mask{0};
};

class TickLoop {
public:
    // `stats` outlives the loop, so counts carry over a configuration reload;
    // each frame published is also offered to `outputs` (which outlive it).
    TickLoop(model::Animator animator, const DaemonConfig& config, Publisher& publisher, TrackerInputs& inputs,
             LoopStats& stats, std::vector<FrameOutput*> outputs = {});

    // One model step scheduled at `step_time_ns`, then its body published.
    void tick(std::int64_t tick_time_ns);
    // One model step: samples in, the animator run, the body kept for output.
    void step(std::int64_t step_time_ns);
    // One output tick: the last step's body, predicted to `output_time_ns`
    // (from the last two steps; not past one step period), published.
    void publish(std::int64_t output_time_ns);
    // Steps and output ticks on absolute CLOCK_MONOTONIC deadlines, the first
    // of both at `first_tick_ns`, until `stop` is set. Waking a step period or
    // more late is counted as an overrun and the deadlines are re-based on now.
    void run(std::int64_t first_tick_ns, const std::atomic<bool>& stop);

    std::int64_t period_ns() const { return period_ns_; }
    std::int64_t output_period_ns() const { return output_period_ns_; }
    // The animator's input of the last tick (what the model saw).
    const model::TrackerInput& last_input() const { return input_; }

private:
    // The newest sample of every role; a role whose newest sample is invalid,
    // or older than its window at `step_time_ns`, is invalid.
    void take_samples(std::int64_t step_time_ns);
    // The published tracker poses; `oldest_sample_ns` of the roles the model used.
    void fill_trackers(std::int64_t& oldest_sample_ns);
    void fill_body(const model::BodyPose& body);
    // A joint of `body` moved faster than kMaxJointSpeed since the last stepped body.
    bool too_fast(const model::BodyPose& body, std::int64_t tick_time_ns) const;
    // output_ = frame_'s body moved on by `ahead` of the last step's motion
    // (previous_ to frame_): rotations extrapolated on the sphere, the
    // positions by forward kinematics from them.
    void predict(float ahead);

    // Output plausibility beyond finiteness: no joint of a person moves faster
    // than this (a fast punch's fist is about 10 m/s); such a body is held, at
    // most kMaxHeldJumps ticks in a row.
    static constexpr double kMaxJointSpeed = 30.0;  // m/s
    static constexpr int kMaxHeldJumps = 3;

    model::Animator animator_;
    Publisher& publisher_;
    TrackerInputs& inputs_;
    model::InputStage stage_;
    float scale_;  // user height / the model's mean-shape height
    double period_, output_period_;
    std::int64_t period_ns_, output_period_ns_;
    Skeleton skeleton_;  // the user's (scaled), for predicted frames

    std::array<TrackerReading, kTrackerRoleCount> readings_{};  // the newest of every role
    std::array<TrackerSample, kTrackerRoleCount> samples_{};    // what this step uses
    model::TrackerInput input_;
    model::PlacedTrackers placed_;
    relia_frame frame_{};       // the last step's
    relia_frame previous_{};    // the step before it
    relia_frame output_{};      // a predicted frame
    bool have_body_ = false;    // frame_ holds a good body to fall back on
    bool can_predict_ = false;  // frame_ and previous_ are consecutive good bodies
    std::int64_t step_time_ns_ = 0, previous_step_time_ns_ = 0;
    LocalPose predicted_local_;
    GlobalPose predicted_global_;
    int held_jumps_ = 0;  // ticks in a row held as too fast
    std::int64_t last_body_tick_ns_ = 0;
    LoopStats& stats_;
    std::vector<FrameOutput*> outputs_;
};

}  // namespace relia::daemon
