// SPDX-License-Identifier: Apache-2.0
// The device-specific half of a hardware driver: the commands that start and
// stop streaming, and the parsing of what the device sends into sensor
// readings in device coordinates (metres, right-handed, +y up). Everything
// else (connecting, timeouts, reconnecting, placing sensors into the room and
// onto tracker roles) is DeviceDriver's, the same for every device.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/drivers/link.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace relia::drivers {

inline constexpr int kMaxSensors = 16;

struct SensorReading {
    RigidPose pose;        // in the device's frame, metres
    bool present = false;  // the device reported this sensor in this frame
    bool valid = false;    // and the report is trustworthy (no gap, no weak signal...)
};

struct SensorFrame {
    std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC, when the bytes arrived
    std::array<SensorReading, kMaxSensors> sensors{};

    void clear(std::int64_t timestamp)
    {
        timestamp_ns = timestamp;
        sensors.fill({});
    }
};

class Protocol {
public:
    virtual ~Protocol() = default;

    virtual std::string_view device_name() const = 0;  // "Razer Hydra"
    // The buffer size for one Link::read.
    virtual std::size_t read_size() const = 0;
    // Puts a freshly opened device into streaming mode.
    virtual Status start(Link& link) = 0;
    // Leaves the device as it was found (e.g. the Hydra back in gamepad mode).
    virtual void stop(Link&) {}
    // A new connection: forget sequence counters and partial frames.
    virtual void reset() = 0;
    // Hands over one message as read; frames come out of next().
    virtual void feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns) = 0;
    // The next complete frame, if the messages fed so far finish one.
    virtual bool next(SensorFrame& frame) = 0;
    // What went wrong in the bytes so far, for people: "3 malformed reports, 1 sequence gap".
    virtual std::string diagnostics() const = 0;
    // How long a started device may stay silent before start() is sent again.
    virtual std::chrono::milliseconds restart_interval() const { return std::chrono::seconds(5); }
};

}  // namespace relia::drivers
