// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/tick_loop.hpp"

#include "relia/core/clock.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <ctime>

namespace relia::daemon {
namespace {

void sleep_until(std::int64_t deadline_ns)
{
    const timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000), static_cast<long>(deadline_ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
}

}  // namespace

void LoopStats::count_refusal(int role, Refusal refusal)
{
    if (refusal != Refusal::None) refused[role][static_cast<int>(refusal) - 1].fetch_add(1, std::memory_order_relaxed);
}

std::uint64_t LoopStats::refused_total(int role) const
{
    std::uint64_t sum = 0;
    for (const auto& count : refused[role]) sum += count.load(std::memory_order_relaxed);
    return sum;
}

std::string LoopStats::describe_refusals() const
{
    RefusalCounts counts;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        for (int c = 0; c < kRefusalCauses; ++c) counts.counts[r][c] = refused[r][c].load(std::memory_order_relaxed);
    return counts.describe();
}

TickLoop::TickLoop(model::Animator animator, const DaemonConfig& config, Publisher& publisher, TrackerInputs& inputs,
                   LoopStats& stats, std::vector<outputs::FrameOutput*> outputs, StepSamples* step_samples)
    : animator_(std::move(animator)),
      publisher_(publisher),
      inputs_(inputs),
      stage_(config.input_calibration()),
      period_(1e9 / config.frame_rate),
      output_period_(1e9 / config.published_rate()),
      period_ns_(static_cast<std::int64_t>(std::llround(period_))),
      output_period_ns_(static_cast<std::int64_t>(std::llround(output_period_))),
      stream_(animator_, stage_.calibration().scale(), period_ns_, output_period_ns_),
      stats_(stats),
      outputs_(std::move(outputs)),
      step_samples_(step_samples)
{
}

void TickLoop::take_samples(std::int64_t step_time_ns)
{
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        inputs_[r].take(readings_[r]);  // nothing new leaves the last one, which ages
        samples_[r] = readings_[r].fresh_at(step_time_ns) ? readings_[r].sample : TrackerSample{};
    }
}

void TickLoop::fill_trackers(std::int64_t& oldest_sample_ns)
{
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        stats_.count_refusal(r, placed_.refusals[r]);
        publisher_.add_refusal(r, placed_.refusals[r]);
        if (input_.valid(r)) {
            oldest_sample_ns = std::min(oldest_sample_ns, readings_[r].timestamp_ns);
            frame_.trackers[r] = placed_.joints[r];
        } else {
            frame_.trackers[r] = RigidPose{};
        }
    }
}

void TickLoop::tick(std::int64_t tick_time_ns)
{
    step(tick_time_ns);
    publish(tick_time_ns);
}

void TickLoop::step(std::int64_t tick_time_ns)
{
    std::int64_t oldest_sample_ns = INT64_MAX;
    take_samples(tick_time_ns);
    if (step_samples_) step_samples_->publish(samples_);
    stage_.apply(samples_, input_, placed_);
    fill_trackers(oldest_sample_ns);

    const model::StepOutcome outcome = stream_.step(input_, tick_time_ns);
    if (outcome.held) stats_.held_frames.fetch_add(1, std::memory_order_relaxed);
    if (outcome.implausible) stats_.implausible_frames.fetch_add(1, std::memory_order_relaxed);
    frame_.validity_mask = input_.valid_mask;
    const std::uint32_t configured = stage_.calibration().configured_mask;
    frame_.confidence = configured ? static_cast<float>(std::popcount(static_cast<std::uint32_t>(input_.valid_mask))) /
                                         static_cast<float>(std::popcount(configured))
                                   : 0.0f;
    frame_.sample_time_ns = oldest_sample_ns == INT64_MAX ? tick_time_ns : oldest_sample_ns;
    stats_.last_mask.store(input_.valid_mask, std::memory_order_relaxed);
}

void TickLoop::publish(std::int64_t output_time_ns)
{
    // The samples since the step, counted as refused at the next step if they are.
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        inputs_[r].take(readings_[r]);
        newest_samples_[r] = readings_[r].fresh_at(output_time_ns) ? readings_[r].sample : TrackerSample{};
    }
    stage_.apply(newest_samples_, newest_input_, newest_placed_);
    stream_.body_at(output_time_ns, frame_, &newest_input_);
    frame_.publish_time_ns = monotonic_now_ns();
    publisher_.publish(frame_);
    publisher_.heartbeat(frame_.publish_time_ns);
    for (outputs::FrameOutput* output : outputs_) output->offer(frame_);
    stats_.ticks.fetch_add(1, std::memory_order_release);
}

void TickLoop::run(std::int64_t first_tick_ns, const std::atomic<bool>& stop)
{
    std::int64_t base = first_tick_ns;
    // Steps and output ticks since `base`; deadlines computed from them do not drift.
    std::int64_t steps = 0, outputs = 0;
    while (!stop.load(std::memory_order_relaxed)) {
        std::int64_t step_at = base + std::llround(static_cast<double>(steps) * period_);
        std::int64_t output_at = base + std::llround(static_cast<double>(outputs) * output_period_);
        std::int64_t deadline = std::min(step_at, output_at);
        sleep_until(deadline);
        const std::int64_t now = monotonic_now_ns();
        if (now - deadline >= period_ns_) {
            stats_.overruns.fetch_add(1, std::memory_order_relaxed);
            publisher_.add_overrun();
            base = deadline = step_at = output_at = now;
            steps = outputs = 0;
        }
        if (step_at == deadline) {
            step(deadline);
            ++steps;
        }
        if (output_at == deadline) {
            publish(deadline);
            ++outputs;
        }
    }
}

}  // namespace relia::daemon
