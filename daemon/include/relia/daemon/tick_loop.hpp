// SPDX-License-Identifier: Apache-2.0
// The fixed-rate loop: each step takes the newest sample of every tracker,
// rejects bad ones and runs the model's step chain (model/body_stream.hpp) at
// the model's rate (frame_rate); each output tick publishes the body at the
// output rate (output_rate, e.g. a 90 Hz headset's), predicted to the tick's
// own time, its head and hands following the samples that came since the
// step (a 90 Hz runtime's, say). At one rate every tick is a step and
// publishes the step's body as it is. It never allocates, never blocks on a driver or a consumer, and
// never publishes NaN.
#pragma once

#include "relia/core/latest_value.hpp"
#include "relia/daemon/config.hpp"
#include "relia/daemon/publisher.hpp"
#include "relia/daemon/sample_window.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/body_stream.hpp"
#include "relia/model/tracker_input.hpp"
#include "relia/outputs/frame_output.hpp"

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
// Each step's samples (world frame, before the input stage), for a reader
// beside the loop: the calibration's capture.
using StepSamples = LatestValue<std::array<TrackerSample, kTrackerRoleCount>>;

// Counters the loop updates and the supervisor reads.
struct LoopStats {
    std::atomic<std::uint64_t> ticks{0};
    std::atomic<std::uint64_t> overruns{0};
    std::atomic<std::uint64_t> implausible_frames{0};  // of those, a joint moved faster than a person can
    std::atomic<std::uint64_t> held_frames{0};         // the model's output was not finite, or implausible
    // Samples the input stage refused, per role and cause (Refusal after None).
    std::array<std::array<std::atomic<std::uint64_t>, kRefusalCauses>, kTrackerRoleCount> refused{};
    void count_refusal(int role, Refusal refusal);  // None counts nothing
    std::uint64_t refused_total(int role) const;
    // "head 120 too far, ..." as RefusalCounts says it; empty when none.
    std::string describe_refusals() const;
    std::atomic<std::uint32_t> last_mask{0};
};

class TickLoop {
public:
    // `stats` outlives the loop, so counts carry over a configuration reload;
    // each frame published is also offered to `outputs` (which outlive it),
    // and each step's samples to `step_samples` when given (it outlives it too).
    TickLoop(model::Animator animator, const DaemonConfig& config, Publisher& publisher, TrackerInputs& inputs,
             LoopStats& stats, std::vector<outputs::FrameOutput*> outputs = {}, StepSamples* step_samples = nullptr);

    // One model step scheduled at `step_time_ns`, then its body published.
    void tick(std::int64_t tick_time_ns);
    // One model step: samples in, the animator run, the body kept for output.
    void step(std::int64_t step_time_ns);
    // One output tick: the last step's body, predicted to `output_time_ns`
    // (from the last two steps; not past one step period) with the head and
    // hands moved as their newest samples moved since the step, published.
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

    model::Animator animator_;
    Publisher& publisher_;
    TrackerInputs& inputs_;
    model::InputStage stage_;
    double period_, output_period_;
    std::int64_t period_ns_, output_period_ns_;
    model::BodyStream stream_;  // runs animator_

    std::array<TrackerReading, kTrackerRoleCount> readings_{};  // the newest of every role
    std::array<TrackerSample, kTrackerRoleCount> samples_{};    // what this step uses
    model::TrackerInput input_;
    model::PlacedTrackers placed_;
    std::array<TrackerSample, kTrackerRoleCount> newest_samples_{};  // at the output tick
    model::TrackerInput newest_input_;                               // and through the input stage
    model::PlacedTrackers newest_placed_;
    model::BodyFrame frame_;  // the last step's trackers, and the body of the last output tick
    LoopStats& stats_;
    std::vector<outputs::FrameOutput*> outputs_;
    StepSamples* step_samples_;
};

}  // namespace relia::daemon
