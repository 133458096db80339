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

Eigen::Quaternionf quaternion(const float (&q)[4]) { return {q[3], q[0], q[1], q[2]}; }

Eigen::Vector3f vector(const float (&v)[3]) { return {v[0], v[1], v[2]}; }

bool finite_body(const model::BodyPose& body)
{
    bool finite = body.root_translation.allFinite();
    for (int j = 0; j < kJointCount; ++j)
        finite = finite && body.positions[j].allFinite() && body.local_rotations[j].coeffs().allFinite();
    return finite;
}

}  // namespace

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
                   LoopStats& stats, std::vector<FrameOutput*> outputs)
    : animator_(std::move(animator)),
      publisher_(publisher),
      inputs_(inputs),
      stage_(config.input_calibration()),
      scale_(stage_.calibration().scale()),
      period_(1e9 / config.frame_rate),
      output_period_(1e9 / config.published_rate()),
      period_ns_(static_cast<std::int64_t>(std::llround(period_))),
      output_period_ns_(static_cast<std::int64_t>(std::llround(output_period_))),
      skeleton_(scale_),
      stats_(stats),
      outputs_(std::move(outputs))
{
    for (int r = 0; r < kTrackerRoleCount; ++r) store(Eigen::Quaternionf::Identity(), frame_.trackers[r].orientation);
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
        if (const Refusal refusal = placed_.refusals[r]; refusal != Refusal::None) {
            stats_.refused[r][static_cast<int>(refusal) - 1].fetch_add(1, std::memory_order_relaxed);
            publisher_.add_refusal(r, refusal);
        }
        if (input_.valid(r)) {
            oldest_sample_ns = std::min(oldest_sample_ns, readings_[r].timestamp_ns);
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
    step(tick_time_ns);
    publish(tick_time_ns);
}

void TickLoop::step(std::int64_t tick_time_ns)
{
    previous_ = frame_;
    previous_step_time_ns_ = step_time_ns_;
    const bool previous_good = have_body_ && !(frame_.flags & RELIA_FRAME_HELD);
    std::int64_t oldest_sample_ns = INT64_MAX;
    take_samples(tick_time_ns);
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
    step_time_ns_ = tick_time_ns;
    can_predict_ = previous_good && !(frame_.flags & RELIA_FRAME_HELD) && step_time_ns_ > previous_step_time_ns_;
    stats_.last_mask.store(input_.valid_mask, std::memory_order_relaxed);
}

void TickLoop::predict(float ahead)
{
    for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Quaternionf now = quaternion(frame_.local_rotations[j]);
        const Eigen::Quaternionf motion = quaternion(previous_.local_rotations[j]).conjugate() * now;  // one step's
        predicted_local_.rotations[j] = (now * Eigen::Quaternionf::Identity().slerp(ahead, motion)).normalized();
        store(predicted_local_.rotations[j], output_.local_rotations[j]);
    }
    const Eigen::Vector3f root = vector(frame_.root_translation);
    predicted_local_.root_position = root + ahead * (root - vector(previous_.root_translation));
    skeleton_.forward(predicted_local_, predicted_global_);
    for (int j = 0; j < kJointCount; ++j) store(predicted_global_.positions[j], output_.positions[j]);
    store(predicted_local_.root_position, output_.root_translation);
}

void TickLoop::publish(std::int64_t output_time_ns)
{
    relia_frame* out = &frame_;
    const std::int64_t ahead_ns = output_time_ns - step_time_ns_;
    if (can_predict_ && ahead_ns > 0) {
        output_ = frame_;
        const double step_ns = static_cast<double>(step_time_ns_ - previous_step_time_ns_);
        predict(static_cast<float>(std::min(1.0, static_cast<double>(ahead_ns) / step_ns)));
        output_.tick_time_ns = output_time_ns;
        out = &output_;
    }
    out->publish_time_ns = monotonic_now_ns();
    publisher_.publish(*out);
    publisher_.heartbeat(out->publish_time_ns);
    for (FrameOutput* output : outputs_) output->offer(*out);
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
