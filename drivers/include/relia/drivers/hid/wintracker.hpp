// SPDX-License-Identifier: Apache-2.0
// VR-Space WintrackerIII (USB HID 09d9:64df): a magnetic tracker with three
// sensors (head and both hands). Byte layouts: docs/hardware.md.
#pragma once

#include "relia/drivers/protocol.hpp"
#include "relia/drivers/sensor_cycle.hpp"

#include <array>
#include <cstdint>
#include <span>

namespace relia::drivers::wintracker {

inline constexpr std::uint16_t kVendorId = 0x09d9;
inline constexpr std::uint16_t kProductId = 0x64df;
inline constexpr std::size_t kReportSize = 24;
inline constexpr int kSensorCount = 3;

struct Record {
    std::uint8_t type = 0;
    int sensor = 0;                                        // 0-2
    RigidPose pose;                                        // project axes, metres, relative to the source
    Eigen::Vector3f angles_deg = Eigen::Vector3f::Zero();  // azimuth, elevation, roll as sent (tenths of a degree / 10)
    bool plausible = false;                                // the quaternion is a unit one
};

Result<Record> parse_report(std::span<const std::uint8_t> bytes);

// Output reports (report number 0 first): enable the sensors, upper hemisphere.
std::array<std::uint8_t, 7> enable_command(const std::array<bool, kSensorCount>& enabled);
std::array<std::uint8_t, 5> hemisphere_command();

class WintrackerProtocol final : public Protocol {
public:
    explicit WintrackerProtocol(int highest_sensor);

    std::string_view device_name() const override { return "WintrackerIII"; }
    std::size_t read_size() const override { return kReportSize; }
    Status start(Link& link) override;
    void reset() override { cycle_.reset(); }
    void feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns) override;
    bool next(SensorFrame& frame) override { return cycle_.next(frame); }
    std::string diagnostics() const override { return std::to_string(malformed_) + " malformed reports"; }

    std::uint64_t malformed_reports() const { return malformed_; }

private:
    int highest_;
    SensorCycle cycle_;
    std::uint64_t malformed_ = 0;
};

}  // namespace relia::drivers::wintracker
