// SPDX-License-Identifier: Apache-2.0
// The replay driver: plays a recording as a tracker source, in real time or as
// fast as possible, looping or not, with seeded loss injection.
#pragma once

#include "relia/core/tracker_source.hpp"
#include "relia/replay/loss.hpp"
#include "relia/replay/recording.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace relia::replay {

enum class Pacing : std::uint8_t { RealTime, AsFastAsPossible };

struct ReplayOptions {
    Pacing pacing = Pacing::RealTime;
    bool loop = false;
    LossSpec loss;
    std::uint64_t seed = 1;
    bool with_pelvis = false;  // the 4-tracker setup; otherwise head and both hands
    // The recording's tracker that feeds each role of the frames (the replay's
    // placement, as Placement::sensor_of_role is a device's); the same by default.
    std::array<TrackerRole, kTrackerRoleCount> tracker_of_role = {TrackerRole::Head, TrackerRole::LeftHand,
                                                                  TrackerRole::RightHand, TrackerRole::Pelvis};
};

class ReplaySource final : public TrackerSource {
public:
    // `recording` is played at its own frame rate (resample() it first to
    // change that). Tracker poses are computed here, once, so poll() only copies.
    ReplaySource(Recording recording, const ReplayOptions& options);

    PollResult poll(TrackerFrame& frame, std::chrono::nanoseconds timeout) override;
    DeviceStatus status() const override;
    std::string_view name() const override { return "replay"; }

    const Recording& recording() const { return recording_; }
    // The recording frame that the frame with this sequence number showed.
    std::size_t recording_frame(std::uint64_t sequence) const { return sequence % recording_.frames.size(); }
    void rewind();  // back to the first frame, same loss masks as the first time

private:
    Recording recording_;
    ReplayOptions options_;
    LossInjector loss_;
    std::vector<std::array<RigidPose, kTrackerRoleCount>> tracker_poses_;
    std::int64_t period_ns_;
    std::int64_t start_ns_ = 0;
    std::uint64_t next_ = 0;
    bool finished_ = false;
};

}  // namespace relia::replay
