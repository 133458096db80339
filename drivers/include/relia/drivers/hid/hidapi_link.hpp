// SPDX-License-Identifier: Apache-2.0
// HID devices through hidapi (hidraw backend): enumeration, and the Link for
// an open device. A device with separate data and command interfaces (the
// Hydra) reads from one and sends output and feature reports to the other;
// if input reports turn up on the command interface, the two are swapped.
#pragma once

#include "relia/drivers/link.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct hid_device_;

namespace relia::drivers::hid {

struct HidDevice {
    std::string path;  // "/dev/hidraw3"
    std::uint16_t vendor_id = 0, product_id = 0;
    int interface_number = -1;
    std::string product, serial;
};

std::vector<HidDevice> enumerate(std::uint16_t vendor_id, std::uint16_t product_id);

struct HidClose {
    void operator()(hid_device_* device) const;
};
using HidHandle = std::unique_ptr<hid_device_, HidClose>;

class HidapiLink final : public Link {
public:
    static Result<std::unique_ptr<HidapiLink>> open(const std::string& data_path, const std::string& command_path);
    // `command` null: the data interface takes commands too.
    HidapiLink(HidHandle data, HidHandle command, std::string data_path, std::string command_path);

    ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
    Status write(std::span<const std::uint8_t> bytes) override;
    Status set_feature(std::span<const std::uint8_t> report) override;
    Result<std::size_t> get_feature(std::span<std::uint8_t> report) override;
    std::string describe() const override { return data_path_; }

private:
    hid_device_* commands() const { return command_ ? command_.get() : data_.get(); }

    HidHandle data_;
    HidHandle command_;
    std::string data_path_;
    std::string command_path_;
};

// What a connector looks for. Interfaces -1: any (a single-interface device).
struct HidTarget {
    std::string name;  // for messages: "Razer Hydra"
    std::uint16_t vendor_id = 0, product_id = 0;
    int data_interface = -1;
    int command_interface = -1;
    std::string path;  // only this hidraw node (the data interface's); "" = the first one found
};

// Finds and opens the target. Absent: Lost. Present but not openable: Error,
// with what to do about permissions.
Connection connect(const HidTarget& target);

}  // namespace relia::drivers::hid
