// SPDX-License-Identifier: Apache-2.0
// What a device sent, message by message with timestamps: `relia
// record-device` writes it, so a user's bug report can be replayed through
// the real parsing and state machine in a test (RecordedLink).
//
// Text, one message per line, in can-utils' `candump -l` style:
//   # relia device recording 1
//   # device hydra
//   (1702450000.123456) 00000000000000070a00...   hex bytes of one message
//   (1702450000.123790) can0 301#0a000b000c000700  a CAN frame (candump -l line)
// Plain `candump -l` logs are accepted as recordings of the "can" device.
#pragma once

#include "relia/core/result.hpp"
#include "relia/drivers/link.hpp"

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace relia::drivers {

inline constexpr int kDeviceRecordingVersion = 1;

struct RecordedMessage {
    std::int64_t time_us = 0;  // wall-clock microseconds since 1970
    std::vector<std::uint8_t> bytes;
};

struct DeviceRecording {
    std::string device;  // "hydra", "wintracker", "latus", "can"
    std::vector<RecordedMessage> messages;
};

Result<DeviceRecording> parse_device_recording(std::string_view text, const std::string& name);
Result<DeviceRecording> read_device_recording(const std::filesystem::path& file);

class DeviceRecordingWriter {
public:
    // `can_interface` non-empty: messages are CAN frames, written as candump lines.
    static Result<DeviceRecordingWriter> create(const std::filesystem::path& file, const std::string& device,
                                                const std::string& can_interface = "");
    // `timestamp_ns` is CLOCK_MONOTONIC, as drivers stamp messages.
    void add(std::span<const std::uint8_t> message, std::int64_t timestamp_ns);
    Status close();
    std::size_t count() const { return count_; }

private:
    DeviceRecordingWriter(std::ofstream out, std::filesystem::path file, std::string can_interface);

    std::ofstream out_;
    std::filesystem::path file_;
    std::string can_interface_;
    std::int64_t realtime_offset_ns_ = 0;
    std::size_t count_ = 0;
};

// Plays a recording back as a device: reads return the recorded messages, at
// their recorded pace or as fast as they are read; writes and feature
// reports are accepted and dropped. After the last message: Ended.
class RecordedLink final : public Link {
public:
    enum class Pacing : std::uint8_t { Recorded, AsFastAsPossible };

    RecordedLink(DeviceRecording recording, std::string name, Pacing pacing);

    ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
    Status write(std::span<const std::uint8_t>) override { return Ok{}; }
    Status set_feature(std::span<const std::uint8_t>) override { return Ok{}; }
    Result<std::size_t> get_feature(std::span<std::uint8_t> report) override { return report.size(); }
    std::string describe() const override { return name_; }

private:
    DeviceRecording recording_;
    std::string name_;
    Pacing pacing_;
    std::size_t next_ = 0;
    std::int64_t start_ns_ = 0;
};

}  // namespace relia::drivers
