#include "relia/daemon/tick_loop.hpp"

#include "relia/drivers/tracker_source.hpp"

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

void store(const Eigen::Quaternionf& q, float (&out)[4])
{
    out[0] = q.x();
    out[1] = q.y();
    out[2] = q.z();
    out[3] = q.w();
}

void store(const Eigen::Vector3f& v, float (&out)[3])
{
    out[0] = v.x();
    out[1] = v.y();
    out[2] = v.z();
}

bool finite_body(const model::BodyPose& body)
{
    bool finite = body.root_translation.allFinite();
    for (int j = 0; j < kJointCount; ++j)
        finite = finite && body.positions[j].allFinite() && body.local_rotations[j].coeffs().allFinite();
    return finite;
}

}  // namespace

TickLoop::TickLoop(model::Animator animator, const DaemonConfig& config, Publisher& publisher, TrackerInputs& inputs,
                   LoopStats& stats, std::vector<FrameOutput*> outputs)
    : animator_(std::move(animator)),
      publisher_(publisher),
      inputs_(inputs),
      stage_(config.input_calibration()),
      scale_(stage_.calibration().scale()),
      period_(1e9 / config.frame_rate),
      period_ns_(static_cast<std::int64_t>(std::llround(period_))),
      stats_(stats),
      outputs_(std::move(outputs))
{
    for (int r = 0; r < kTrackerRoleCount; ++r) store(Eigen::Quaternionf::Identity(), frame_.trackers[r].orientation);
}

void TickLoop::take_samples()
{
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        TrackerReading reading;
        // No fresh sample this tick: invalid for the model, whatever came before.
        if (!inputs_[r].take(reading) || !reading.sample.valid()) {
            samples_[r] = {};
            continue;
        }
        samples_[r] = reading.sample;
        sample_times_ns_[r] = reading.timestamp_ns;
    }
}

void TickLoop::fill_trackers(std::int64_t& oldest_sample_ns)
{
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        if (placed_.rejected_mask & (1u << r)) stats_.rejected[r].fetch_add(1, std::memory_order_relaxed);
        if (input_.valid(r)) {
            oldest_sample_ns = std::min(oldest_sample_ns, sample_times_ns_[r]);
            store(placed_.joints[r].position, frame_.trackers[r].position);
            store(placed_.joints[r].orientation, frame_.trackers[r].orientation);
        } else {
            frame_.trackers[r] = relia_pose{};
            store(Eigen::Quaternionf::Identity(), frame_.trackers[r].orientation);
        }
    }
}

bool TickLoop::too_fast(const model::BodyPose& body, std::int64_t tick_time_ns) const
{
    const double seconds =
        static_cast<double>(std::max<std::int64_t>(tick_time_ns - last_body_tick_ns_, period_ns_)) / 1e9;
    const float reach = static_cast<float>(kMaxJointSpeed * seconds);
    for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Vector3f published(frame_.positions[j][0], frame_.positions[j][1], frame_.positions[j][2]);
        if ((body.positions[j] * scale_ - published).norm() > reach) return true;
    }
    return false;
}

void TickLoop::fill_body(const model::BodyPose& body)
{
    for (int j = 0; j < kJointCount; ++j) {
        store(body.local_rotations[j], frame_.local_rotations[j]);
        store(Eigen::Vector3f(body.positions[j] * scale_), frame_.positions[j]);
    }
    store(Eigen::Vector3f(body.root_translation * scale_), frame_.root_translation);
}

void TickLoop::tick(std::int64_t tick_time_ns)
{
    std::int64_t oldest_sample_ns = INT64_MAX;
    take_samples();
    stage_.apply(samples_, input_, placed_);
    fill_trackers(oldest_sample_ns);

    const model::BodyPose& body = animator_.step(input_);
    frame_.flags = body.predicted ? RELIA_FRAME_PREDICTED : 0u;
    const bool finite = finite_body(body);
    // A real jump (the user recentred the play space) goes through after a few ticks.
    const bool implausible = finite && have_body_ && held_jumps_ < kMaxHeldJumps && too_fast(body, tick_time_ns);
    if (finite && !implausible) {
        fill_body(body);
        have_body_ = true;
        held_jumps_ = 0;
        last_body_tick_ns_ = tick_time_ns;
    } else {
        // The animator already guards against NaN; the output never carries it either way.
        stats_.held_frames.fetch_add(1, std::memory_order_relaxed);
        if (implausible) {
            ++held_jumps_;
            stats_.implausible_frames.fetch_add(1, std::memory_order_relaxed);
        }
        if (!have_body_) {  // nothing to hold yet: identity rotations at the origin
            for (int j = 0; j < kJointCount; ++j) {
                store(Eigen::Quaternionf::Identity(), frame_.local_rotations[j]);
                store(Eigen::Vector3f::Zero(), frame_.positions[j]);
            }
            store(Eigen::Vector3f::Zero(), frame_.root_translation);
        }
        frame_.flags |= RELIA_FRAME_HELD;
    }
    frame_.validity_mask = input_.valid_mask;
    const std::uint32_t configured = stage_.calibration().configured_mask;
    frame_.confidence = configured ? static_cast<float>(std::popcount(static_cast<std::uint32_t>(input_.valid_mask))) /
                                         static_cast<float>(std::popcount(configured))
                                   : 0.0f;
    frame_.tick_time_ns = tick_time_ns;
    frame_.sample_time_ns = oldest_sample_ns == INT64_MAX ? tick_time_ns : oldest_sample_ns;
    frame_.publish_time_ns = monotonic_now_ns();
    publisher_.publish(frame_);
    publisher_.heartbeat(frame_.publish_time_ns);
    for (FrameOutput* output : outputs_) output->offer(frame_);
    stats_.last_mask.store(input_.valid_mask, std::memory_order_relaxed);
    stats_.ticks.fetch_add(1, std::memory_order_release);
}

void TickLoop::run(std::int64_t first_tick_ns, const std::atomic<bool>& stop)
{
    std::int64_t base = first_tick_ns;
    std::int64_t index = 0;  // ticks since `base`; deadlines computed from it do not drift
    while (!stop.load(std::memory_order_relaxed)) {
        std::int64_t deadline = base + std::llround(static_cast<double>(index) * period_);
        sleep_until(deadline);
        const std::int64_t now = monotonic_now_ns();
        if (now - deadline >= period_ns_) {
            stats_.overruns.fetch_add(1, std::memory_order_relaxed);
            publisher_.add_overrun();
            base = deadline = now;
            index = 0;
        }
        tick(deadline);
        ++index;
    }
}

}  // namespace relia::daemon
