// SPDX-License-Identifier: Apache-2.0
// Razer Hydra (USB HID 1532:0300): two magnetic 6DoF controllers around a base.
// Byte layouts: docs/hardware.md.
#pragma once

#include "relia/drivers/protocol.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>

namespace relia::drivers::hydra {

inline constexpr std::uint16_t kVendorId = 0x1532;
inline constexpr std::uint16_t kProductId = 0x0300;
inline constexpr std::size_t kReportSize = 52;
inline constexpr std::size_t kFeatureSize = 91;  // byte 0 is the report number (0)
inline constexpr int kControllerCount = 2;

struct Controller {
    RigidPose pose;                  // project axes, metres, relative to the base; hemisphere unresolved
    bool plausible = false;          // the quaternion is a unit one
    std::uint8_t buttons = 0;        // 0x01 bumper, 0x02 "3", 0x04 "1", 0x08 "2", 0x10 "4", 0x20 start, 0x40 stick
    float stick_x = 0, stick_y = 0;  // -1..1
    float trigger = 0;               // 0..1
};

struct Report {
    std::uint8_t sequence = 0;
    std::array<Controller, kControllerCount> controllers{};
};

// One input report; an error says what is wrong with it.
Result<Report> parse_report(std::span<const std::uint8_t> bytes);

// The feature report that switches the Hydra to motion mode (true) or back to
// its boot-time gamepad mode (false).
std::array<std::uint8_t, kFeatureSize> mode_report(bool motion);

// Resolves the magnetic hemisphere ambiguity: a position may come back
// mirrored through the base. The first position is taken in the upper
// hemisphere (the base below the hands); after that, the sign closer to the
// previous position wins.
class Hemisphere {
public:
    Eigen::Vector3f resolve(const Eigen::Vector3f& position);
    void reset() { previous_.reset(); }

private:
    std::optional<Eigen::Vector3f> previous_;
};

class HydraProtocol final : public Protocol {
public:
    std::string_view device_name() const override { return "Razer Hydra"; }
    std::size_t read_size() const override { return kReportSize; }
    Status start(Link& link) override;
    void stop(Link& link) override;
    void reset() override;
    void feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns) override;
    bool next(SensorFrame& frame) override;
    std::string diagnostics() const override;

    std::uint64_t malformed_reports() const { return malformed_; }
    std::uint64_t sequence_gaps() const { return gaps_; }

private:
    std::array<std::uint8_t, kReportSize> report_{};
    std::size_t size_ = 0;
    std::int64_t timestamp_ns_ = 0;
    bool pending_ = false;
    std::optional<std::uint8_t> last_sequence_;
    std::array<Hemisphere, kControllerCount> hemispheres_;
    std::uint64_t malformed_ = 0;
    std::uint64_t gaps_ = 0;
};

}  // namespace relia::drivers::hydra
