// The interface every tracker source implements: hardware drivers and the
// replay driver alike. A source yields frames of up to four tracker poses, each
// with validity flags, stamped with CLOCK_MONOTONIC time.
#pragma once

#include "relia/model/features.hpp"
#include "relia/model/skeleton.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

namespace relia::drivers {

using model::TrackerRole;
using model::kTrackerRoleCount;

// Bits of TrackerSample::flags. Valid means a measured value this tick; a
// sample without it must not be used by anyone downstream, whatever its pose.
// The remaining bits are reserved for later flags (predicted, weak signal...).
enum TrackerFlag : std::uint32_t {
    kTrackerValid = 1u << 0,
};

struct TrackerSample {
    model::RigidPose pose;
    std::uint32_t flags = 0;

    bool valid() const { return (flags & kTrackerValid) != 0; }
};

struct TrackerFrame {
    std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC, when the poses were measured
    std::uint64_t sequence = 0;     // frame counter of the source
    std::array<TrackerSample, kTrackerRoleCount> trackers{};

    TrackerSample& operator[](TrackerRole role) { return trackers[static_cast<int>(role)]; }
    const TrackerSample& operator[](TrackerRole role) const { return trackers[static_cast<int>(role)]; }
    // Bit r set when the tracker of role r is valid.
    std::uint8_t validity_mask() const;
    // The animator's input: the poses and the validity mask.
    model::TrackerInput model_input() const;
};

enum class DeviceState : std::uint8_t {
    Connected,  // delivering samples
    Lost,       // was connected, no samples now (unplugged, out of range)
    Error,      // cannot deliver: see the status message
    Finished,   // a finite source (a recording) reached its end
};

struct DeviceStatus {
    DeviceState state = DeviceState::Connected;
    std::string message;  // for people: what is going on and what to do
};

std::string_view device_state_name(DeviceState state);

enum class PollResult : std::uint8_t {
    Frame,     // `frame` holds a new frame
    Timeout,   // nothing new before the timeout
    Finished,  // the source has ended and will yield nothing more
    Error,     // see status()
};

class TrackerSource {
public:
    virtual ~TrackerSource() = default;

    // Waits at most `timeout` for the next frame. Must not allocate once the
    // source is streaming.
    virtual PollResult poll(TrackerFrame& frame, std::chrono::nanoseconds timeout) = 0;
    virtual DeviceStatus status() const = 0;
    virtual std::string_view name() const = 0;
};

// CLOCK_MONOTONIC now, in nanoseconds.
std::int64_t monotonic_now_ns();

}  // namespace relia::drivers
