// SPDX-License-Identifier: Apache-2.0
// The transport seam every hardware driver talks through: read one message
// with a timeout, write one, and HID feature reports. The real transports
// (hidapi, libusb, SocketCAN) and the test ones (a socketpair, a recorded
// session) all implement it, so the device code above it is the same.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/tracker_source.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

namespace relia::drivers {

enum class ReadStatus : std::uint8_t {
    Data,          // `size` bytes arrived
    Timeout,       // nothing before the timeout
    Disconnected,  // the device went away (unplugged); reopen to go on
    Ended,         // a recorded session reached its end
    Failed,        // an I/O error other than a disconnect
};

struct ReadResult {
    ReadStatus status = ReadStatus::Timeout;
    std::size_t size = 0;
};

class Link {
public:
    virtual ~Link() = default;

    // One message: an input report, the bytes of one bulk transfer, one CAN frame.
    virtual ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) = 0;
    // An output report (byte 0 the report number), a bulk OUT transfer, a CAN frame.
    virtual Status write(std::span<const std::uint8_t> bytes) = 0;
    // HID feature reports, byte 0 the report number. Other links have none.
    virtual Status set_feature(std::span<const std::uint8_t> report);
    virtual Result<std::size_t> get_feature(std::span<std::uint8_t> report);
    // Where it is connected, for people: "/dev/hidraw3", "usb 1-4", "can0".
    virtual std::string describe() const = 0;
};

// The outcome of trying to open a device: a link, or why not. A device that
// is absent is Lost; one that is present but cannot be opened is Error.
struct Connection {
    std::unique_ptr<Link> link;
    DeviceStatus status;
};

// Opens the device anew: called at start and again after every disconnect.
using Connector = std::function<Connection()>;

}  // namespace relia::drivers
