// SPDX-License-Identifier: Apache-2.0
// The interface every tracker source implements: hardware drivers and the
// replay driver alike. A source yields tracker frames (core/tracker_frame.hpp).
#pragma once

#include "relia/core/clock.hpp"
#include "relia/core/tracker_frame.hpp"

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

namespace relia {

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

}  // namespace relia
