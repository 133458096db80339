// SPDX-License-Identifier: Apache-2.0
#include "relia/replay/replay_source.hpp"

#include <cmath>
#include <ctime>

namespace relia::replay {

ReplaySource::ReplaySource(Recording recording, const ReplayOptions& options)
    : recording_(std::move(recording)),
      options_(options),
      loss_(options.loss, options.seed),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / recording_.frame_rate)))
{
    const Skeleton skeleton;
    tracker_poses_.reserve(recording_.frames.size());
    GlobalPose global;
    for (const LocalPose& pose : recording_.frames) {
        skeleton.forward(pose, global);
        auto& poses = tracker_poses_.emplace_back();
        for (int r = 0; r < kTrackerRoleCount; ++r) poses[r] = global.joint(kTrackerJoint[r]);
    }
    finished_ = recording_.frames.empty();
}

void ReplaySource::rewind()
{
    loss_.reset();
    next_ = 0;
    start_ns_ = 0;
    finished_ = recording_.frames.empty();
}

PollResult ReplaySource::poll(TrackerFrame& frame, std::chrono::nanoseconds timeout)
{
    if (finished_) return PollResult::Finished;
    const std::int64_t now = monotonic_now_ns();
    if (next_ == 0) start_ns_ = now;
    const std::int64_t due = start_ns_ + static_cast<std::int64_t>(next_) * period_ns_;
    if (options_.pacing == Pacing::RealTime && due > now) {
        if (due - now > timeout.count()) {
            const std::int64_t until = now + timeout.count();
            const timespec ts{static_cast<time_t>(until / 1'000'000'000), static_cast<long>(until % 1'000'000'000)};
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
            return PollResult::Timeout;
        }
        const timespec ts{static_cast<time_t>(due / 1'000'000'000), static_cast<long>(due % 1'000'000'000)};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
    }

    const std::size_t index = recording_frame(next_);
    const std::uint8_t lost = loss_.next_lost_mask();
    frame.timestamp_ns = due;
    frame.sequence = next_;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        const TrackerRole tracker = options_.tracker_of_role[r];
        const bool present = tracker != TrackerRole::Pelvis || options_.with_pelvis;
        TrackerSample& sample = frame.trackers[r];
        if (present && !(lost & role_bit(r))) {
            sample.pose = tracker_poses_[index][static_cast<int>(tracker)];
            sample.flags = kTrackerValid;
        } else {
            sample = TrackerSample{};  // a lost tracker carries no pose
        }
    }
    ++next_;
    if (!options_.loop && next_ >= recording_.frames.size()) finished_ = true;
    return PollResult::Frame;
}

DeviceStatus ReplaySource::status() const
{
    if (finished_) return {DeviceState::Finished, "replay: end of recording"};
    return {DeviceState::Connected, "replay: " + recording_.provenance + " at " +
                                        std::to_string(recording_.frame_rate) + " Hz, loss " + describe(options_.loss)};
}

}  // namespace relia::replay
