// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/usb/latus.hpp"

#include "relia/drivers/axes.hpp"

#include <algorithm>
#include <cstring>
#include <string_view>

namespace relia::drivers::latus {
namespace {

constexpr float kMetresPerInch = 0.0254f;

float read_f32(const std::uint8_t* bytes)
{
    float value;
    std::memcpy(&value, bytes, sizeof value);
    return value;
}

bool known_status(std::uint8_t status) { return status == ' ' || (status >= 'A' && status <= 'Z'); }

Status send(Link& link, std::string_view command)
{
    return link.write(std::span(reinterpret_cast<const std::uint8_t*>(command.data()), command.size()));
}

}  // namespace

Result<Record> parse_record(std::span<const std::uint8_t> bytes)
{
    if (bytes.size() < kRecordSize)
        return Error{"Latus record of " + std::to_string(bytes.size()) + " bytes, expected " +
                     std::to_string(kRecordSize)};
    if (bytes[0] != 'L' || bytes[1] != 'U') return Error{"Latus record: does not start with \"LU\""};
    if (bytes[2] < 1 || bytes[2] > kMaxStation)
        return Error{"Latus record: byte 2 (station) is " + std::to_string(bytes[2]) + ", expected 1 to " +
                     std::to_string(kMaxStation)};
    if (!known_status(bytes[4]))
        return Error{"Latus record: byte 4 (status) is " + std::to_string(bytes[4]) + ", expected ' ' or 'A'-'Z'"};
    if (bytes[44] != ' ') return Error{"Latus record: byte 44 is " + std::to_string(bytes[44]) + ", expected ' '"};
    Record record;
    record.station = bytes[2];
    record.status = static_cast<char>(bytes[4]);
    const std::uint8_t* p = bytes.data() + 8;
    const Eigen::Vector3f position(read_f32(p), read_f32(p + 4), read_f32(p + 8));
    const Eigen::Quaternionf q(read_f32(p + 12), read_f32(p + 16), read_f32(p + 20), read_f32(p + 24));
    record.plausible = position.allFinite() && is_unit_quaternion(q);
    record.pose = from_polhemus_axes(position * kMetresPerInch, record.plausible ? q : Eigen::Quaternionf::Identity());
    record.timestamp_ms = read_u32(bytes.data() + 36);
    record.frame_count = read_u32(bytes.data() + 40);
    return record;
}

std::array<std::uint8_t, kRecordSize> encode_record(const Record& record, const Eigen::Vector3f& position_inches,
                                                    const Eigen::Quaternionf& device_quaternion)
{
    std::array<std::uint8_t, kRecordSize> bytes{};
    bytes[0] = 'L';
    bytes[1] = 'U';
    bytes[2] = static_cast<std::uint8_t>(record.station);
    bytes[3] = 'C';
    bytes[4] = static_cast<std::uint8_t>(record.status);
    const std::uint16_t payload = kRecordSize - 8;
    std::memcpy(bytes.data() + 6, &payload, 2);
    const float fields[7] = {position_inches.x(),   position_inches.y(),   position_inches.z(),  device_quaternion.w(),
                             device_quaternion.x(), device_quaternion.y(), device_quaternion.z()};
    std::memcpy(bytes.data() + 8, fields, sizeof fields);
    std::memcpy(bytes.data() + 36, &record.timestamp_ms, 4);
    std::memcpy(bytes.data() + 40, &record.frame_count, 4);
    bytes[44] = ' ';
    return bytes;
}

void RecordStream::feed(std::span<const std::uint8_t> bytes)
{
    if (bytes.size() > buffer_.size()) {  // keep the newest bytes
        skipped_ += bytes.size() - buffer_.size();
        bytes = bytes.last(buffer_.size());
    }
    if (size_ + bytes.size() > buffer_.size()) drop(size_ + bytes.size() - buffer_.size());
    std::copy(bytes.begin(), bytes.end(), buffer_.begin() + static_cast<std::ptrdiff_t>(size_));
    size_ += bytes.size();
}

void RecordStream::drop(std::size_t count)
{
    count = std::min(count, size_);
    std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(count),
              buffer_.begin() + static_cast<std::ptrdiff_t>(size_), buffer_.begin());
    size_ -= count;
}

bool RecordStream::next(Record& record)
{
    for (;;) {
        // Scan for "LU"; a lone 'L' at the very end may be the start of one.
        std::size_t start = 0;
        while (start + 1 < size_ && !(buffer_[start] == 'L' && buffer_[start + 1] == 'U')) ++start;
        if (start + 1 >= size_ && !(size_ > 0 && buffer_[size_ - 1] == 'L')) start = size_;
        skipped_ += start;
        drop(start);
        if (size_ < kRecordSize) return false;
        const Result<Record> parsed = parse_record(std::span(buffer_.data(), kRecordSize));
        if (parsed) {
            record = *parsed;
            drop(kRecordSize);
            return true;
        }
        ++skipped_;  // corrupt: look for the next "LU" after this one
        drop(1);
    }
}

LatusProtocol::LatusProtocol(int highest_station) : cycle_(std::min(highest_station, kMaxStation)) { reset(); }

Status LatusProtocol::start(Link& link)
{
    // Binary output; position, quaternion, timestamp, frame count; continuous.
    for (std::string_view command : {"F1\r", "O*,2,7,8,9,0\r", "C\r"})
        if (Status s = send(link, command); !s) return s;
    return Ok{};
}

void LatusProtocol::stop(Link& link) { (void)send(link, "P\r"); }

void LatusProtocol::reset()
{
    stream_.reset();
    cycle_.reset();
    last_frame_.fill(-1);
}

void LatusProtocol::feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns)
{
    stream_.feed(message);
    timestamp_ns_ = timestamp_ns;
}

bool LatusProtocol::next(SensorFrame& frame)
{
    Record record;
    while (!cycle_.next(frame)) {
        if (!stream_.next(record)) return false;
        std::int64_t& last = last_frame_[record.station];
        const bool gap = last >= 0 && record.frame_count != static_cast<std::uint32_t>(last + 1);
        if (gap) ++gaps_;
        last = record.frame_count;
        cycle_.add(record.station, {record.pose, true, record.plausible && record.status == ' ' && !gap},
                   timestamp_ns_);
    }
    return true;
}

}  // namespace relia::drivers::latus
