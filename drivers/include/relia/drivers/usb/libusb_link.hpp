// SPDX-License-Identifier: Apache-2.0
// USB devices with bulk endpoints through libusb: the Link reads the IN
// endpoint and writes the OUT endpoint of one claimed interface.
#pragma once

#include "relia/drivers/link.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct libusb_context;
struct libusb_device_handle;

namespace relia::drivers::usb {

struct UsbTarget {
    std::string name;  // for messages
    std::uint16_t vendor_id = 0, product_id = 0;
    int interface_number = 0;
    std::uint8_t endpoint_in = 0, endpoint_out = 0;
    std::string port;  // only the device at this "BUS-PORT.PORT" path (as in /sys/bus/usb/devices); "" = the first
};

struct UsbDevice {
    std::string port;  // "1-4.2"
    std::string node;  // "/dev/bus/usb/001/007"
    std::uint16_t vendor_id = 0, product_id = 0;
};

struct ContextClose {
    void operator()(libusb_context* context) const;
};
struct HandleClose {
    void operator()(libusb_device_handle* handle) const;
};

// The devices with these ids.
std::vector<UsbDevice> enumerate(std::uint16_t vendor_id, std::uint16_t product_id);

class LibusbLink final : public Link {
public:
    LibusbLink(std::unique_ptr<libusb_context, ContextClose> context,
               std::unique_ptr<libusb_device_handle, HandleClose> handle, const UsbTarget& target, std::string port);
    ~LibusbLink() override;

    ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
    Status write(std::span<const std::uint8_t> bytes) override;
    std::string describe() const override { return "usb " + port_; }

private:
    std::unique_ptr<libusb_context, ContextClose> context_;
    std::unique_ptr<libusb_device_handle, HandleClose> handle_;
    UsbTarget target_;
    std::string port_;
};

// Finds, opens and claims the target. Absent: Lost. Present but not
// openable: Error, with what to do about permissions.
Connection connect(const UsbTarget& target);

}  // namespace relia::drivers::usb
