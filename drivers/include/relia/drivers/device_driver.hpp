// SPDX-License-Identifier: Apache-2.0
// A hardware tracker source: one device behind a Link, driven through an
// explicit state machine that is the same for every device:
//
//   Closed --open ok, start sent--> Starting --first message--> Streaming
//     ^  \--open failed: retry every retry_interval                 |
//     |                                                             |
//     +---- read says disconnected (unplug): trackers lost ---------+
//
// While Streaming, silence longer than stale_after marks the trackers invalid
// (one all-invalid frame) and silence longer than silent_after goes back to
// Starting (the start commands are sent again). Starting re-sends them every
// Protocol::restart_interval until messages flow.
#pragma once

#include "relia/drivers/link.hpp"
#include "relia/drivers/placement.hpp"
#include "relia/drivers/protocol.hpp"

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace relia::drivers {

struct DriverTimings {
    std::chrono::milliseconds stale_after{100};
    std::chrono::milliseconds silent_after{1000};
    std::chrono::milliseconds retry_interval{500};
};

// Called with every message read from the device: `relia record-device`.
using MessageTap = std::function<void(std::span<const std::uint8_t> message, std::int64_t timestamp_ns)>;

class DeviceDriver final : public TrackerSource {
public:
    enum class Phase : std::uint8_t { Closed, Starting, Streaming };

    DeviceDriver(std::string name, std::unique_ptr<Protocol> protocol, Connector connector, const Placement& placement,
                 const DriverTimings& timings = {});
    ~DeviceDriver() override;  // stops streaming on a connected device
    DeviceDriver(const DeviceDriver&) = delete;
    DeviceDriver& operator=(const DeviceDriver&) = delete;

    PollResult poll(TrackerFrame& frame, std::chrono::nanoseconds timeout) override;
    DeviceStatus status() const override { return status_; }
    std::string_view name() const override { return name_; }

    Phase phase() const { return phase_; }
    const Protocol& protocol() const { return *protocol_; }
    void set_tap(MessageTap tap) { tap_ = std::move(tap); }

private:
    void connect(std::int64_t now);
    void disconnect(std::string why);
    void send_start(std::int64_t now);
    bool check_silence(std::int64_t now, TrackerFrame& frame);
    void set_status(DeviceState state, std::string message);

    std::string name_;
    std::unique_ptr<Protocol> protocol_;
    Connector connector_;
    Placement placement_;
    DriverTimings timings_;
    MessageTap tap_;

    std::unique_ptr<Link> link_;
    std::vector<std::uint8_t> buffer_;
    SensorFrame sensor_frame_{};
    DeviceStatus status_;
    Phase phase_ = Phase::Closed;
    bool ended_ = false;
    bool stale_reported_ = false;
    std::int64_t next_connect_ns_ = 0;
    std::int64_t started_ns_ = 0;
    std::int64_t last_message_ns_ = 0;
    std::uint64_t sequence_ = 0;
};

}  // namespace relia::drivers
