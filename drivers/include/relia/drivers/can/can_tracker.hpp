// SPDX-License-Identifier: Apache-2.0
// The Relia CAN tracker protocol, version 1: how custom tracker hardware
// sends 6DoF poses over CAN (documented for implementers in drivers/can/PROTOCOL.md).
//
// Classic CAN, 11-bit identifiers, 8 data bytes. Tracker t (0-15) sends two
// frames per sample, in either order:
//   base_id + 2t      position:    int16 x, y, z (0.5 mm), uint8 sequence, uint8 status
//   base_id + 2t + 1  orientation: int16 x, y, z of the unit quaternion (1/32767),
//                                  w = +sqrt(1 - x^2 - y^2 - z^2), uint8 sequence, uint8 reserved (0)
// Little-endian, project axes (right-handed, +y up, metres). The sequence
// counter goes up by one per sample and wraps at 255; the two frames of a
// sample carry the same one. Status: 0 tracking, 1 weak signal, 2 not tracking.
#pragma once

#include "relia/drivers/protocol.hpp"
#include "relia/drivers/sensor_cycle.hpp"

#include <linux/can.h>

#include <array>
#include <cstdint>
#include <span>

namespace relia::drivers::can_tracker {

inline constexpr std::uint32_t kDefaultBaseId = 0x300;
inline constexpr int kMaxTrackers = 16;
inline constexpr float kMetresPerUnit = 0.0005f;

enum class SampleStatus : std::uint8_t { Tracking = 0, WeakSignal = 1, NotTracking = 2 };

struct Sample {
    int tracker = 0;
    RigidPose pose;
    std::uint8_t sequence = 0;
    std::uint8_t status = 0;
};

// The two frames of a sample (position first). Positions are clamped to the
// int16 range (+-16.38 m); w of the quaternion is made non-negative.
std::array<can_frame, 2> encode(const Sample& sample, std::uint32_t base_id = kDefaultBaseId);

// One frame of the protocol, decoded on its own.
struct Part {
    int tracker = 0;
    bool orientation = false;                       // else position
    Eigen::Vector3f xyz = Eigen::Vector3f::Zero();  // metres, or the quaternion's vector part
    std::uint8_t sequence = 0;
    std::uint8_t status = 0;
};

Result<Part> parse_frame(const can_frame& frame, std::uint32_t base_id = kDefaultBaseId);

class CanTrackerProtocol final : public Protocol {
public:
    CanTrackerProtocol(std::uint32_t base_id, int highest_tracker);

    std::string_view device_name() const override { return "CAN trackers"; }
    std::size_t read_size() const override { return sizeof(can_frame); }
    Status start(Link&) override { return Ok{}; }  // trackers stream on their own
    // Trackers send without being asked: silence does not call for a restart.
    std::chrono::milliseconds restart_interval() const override { return std::chrono::hours(1); }
    void reset() override;
    void feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns) override;
    bool next(SensorFrame& frame) override { return cycle_.next(frame); }
    std::string diagnostics() const override
    {
        return std::to_string(malformed_) + " frames not of the protocol, " + std::to_string(gaps_) + " sequence gaps";
    }

    std::uint64_t malformed_frames() const { return malformed_; }

private:
    struct Pending {
        Part position, orientation;
        bool has_position = false, has_orientation = false;
        int last_sequence = -1;
    };

    std::uint32_t base_id_;
    SensorCycle cycle_;
    std::array<Pending, kMaxTrackers> pending_{};
    std::uint64_t malformed_ = 0;
    std::uint64_t gaps_ = 0;
};

}  // namespace relia::drivers::can_tracker
