// SPDX-License-Identifier: Apache-2.0
// Polhemus Liberty Latus (USB 0f44:ff20, bulk endpoints): magnetic 6DoF with
// several wireless stations. Byte layouts: docs/hardware.md.
#pragma once

#include "relia/drivers/protocol.hpp"
#include "relia/drivers/sensor_cycle.hpp"

#include <array>
#include <cstdint>
#include <span>

namespace relia::drivers::latus {

inline constexpr std::uint16_t kVendorId = 0x0f44;
inline constexpr std::uint16_t kProductId = 0xff20;
inline constexpr std::uint8_t kEndpointOut = 0x04;
inline constexpr std::uint8_t kEndpointIn = 0x88;
inline constexpr std::size_t kRecordSize = 45;
inline constexpr int kMaxStation = kMaxSensors - 1;  // stations are numbered from 1

struct Record {
    int station = 0;
    char status = ' ';  // ' ' tracking; 'A'-'F' weak signal and similar
    RigidPose pose;     // project axes, metres, relative to the source
    std::uint32_t timestamp_ms = 0;
    std::uint32_t frame_count = 0;
    bool plausible = false;  // the quaternion is a unit one
};

// One 45-byte record starting at "LU".
Result<Record> parse_record(std::span<const std::uint8_t> bytes);

// A record as the device sends it: for tests and for simulators.
std::array<std::uint8_t, kRecordSize> encode_record(const Record& record, const Eigen::Vector3f& position_inches,
                                                    const Eigen::Quaternionf& device_quaternion);

// Splits the byte stream of the bulk IN endpoint into records, resynchronising
// on "LU" after corrupt bytes. Fixed capacity: no allocation.
class RecordStream {
public:
    void feed(std::span<const std::uint8_t> bytes);
    // The next well-formed record, if a whole one has arrived.
    bool next(Record& record);
    void reset() { size_ = 0; }
    std::uint64_t skipped_bytes() const { return skipped_; }

private:
    void drop(std::size_t count);

    std::array<std::uint8_t, 4096> buffer_{};
    std::size_t size_ = 0;
    std::uint64_t skipped_ = 0;
};

class LatusProtocol final : public Protocol {
public:
    explicit LatusProtocol(int highest_station);

    std::string_view device_name() const override { return "Polhemus Liberty Latus"; }
    std::size_t read_size() const override { return 512; }
    Status start(Link& link) override;
    void stop(Link& link) override;
    void reset() override;
    void feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns) override;
    bool next(SensorFrame& frame) override;
    std::string diagnostics() const override
    {
        return std::to_string(stream_.skipped_bytes()) + " bytes skipped to resynchronise, " + std::to_string(gaps_) +
               " frame-count gaps";
    }

    const RecordStream& stream() const { return stream_; }
    std::uint64_t frame_gaps() const { return gaps_; }

private:
    RecordStream stream_;
    SensorCycle cycle_;
    std::array<std::int64_t, kMaxSensors> last_frame_{};  // -1: none yet
    std::int64_t timestamp_ns_ = 0;
    std::uint64_t gaps_ = 0;
};

}  // namespace relia::drivers::latus
