// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/can/can_tracker.hpp"

#include "relia/drivers/axes.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace relia::drivers::can_tracker {
namespace {

void put_i16(std::uint8_t* at, float value)
{
    const auto v = static_cast<std::int16_t>(std::lround(std::clamp(value, -32767.0f, 32767.0f)));
    const auto u = static_cast<std::uint16_t>(v);
    at[0] = static_cast<std::uint8_t>(u & 0xff);
    at[1] = static_cast<std::uint8_t>(u >> 8);
}

can_frame frame_with_id(std::uint32_t id)
{
    can_frame frame{};
    frame.can_id = id;
    frame.len = 8;
    return frame;
}

}  // namespace

std::array<can_frame, 2> encode(const Sample& sample, std::uint32_t base_id)
{
    const std::uint32_t id = base_id + 2 * static_cast<std::uint32_t>(sample.tracker);
    can_frame position = frame_with_id(id);
    for (int i = 0; i < 3; ++i) put_i16(position.data + 2 * i, sample.pose.position[i] / kMetresPerUnit);
    position.data[6] = sample.sequence;
    position.data[7] = sample.status;
    can_frame orientation = frame_with_id(id + 1);
    Eigen::Quaternionf q = sample.pose.orientation.normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    for (int i = 0; i < 3; ++i) put_i16(orientation.data + 2 * i, q.vec()[i] * 32767.0f);
    orientation.data[6] = sample.sequence;
    return {position, orientation};
}

Result<Part> parse_frame(const can_frame& frame, std::uint32_t base_id)
{
    const std::uint32_t id = frame.can_id & CAN_EFF_MASK;
    if (frame.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG))
        return Error{"CAN frame " + std::to_string(id) + ": extended, remote or error frame"};
    if (id < base_id || id >= base_id + 2 * kMaxTrackers)
        return Error{"CAN frame id " + std::to_string(id) + " is not a tracker's (base " + std::to_string(base_id) +
                     ")"};
    if (frame.len != 8)
        return Error{"CAN frame id " + std::to_string(id) + ": " + std::to_string(frame.len) +
                     " data bytes, expected 8"};
    Part part;
    part.tracker = static_cast<int>((id - base_id) / 2);
    part.orientation = ((id - base_id) & 1) != 0;
    const Eigen::Vector3f raw(read_i16(frame.data), read_i16(frame.data + 2), read_i16(frame.data + 4));
    part.xyz = part.orientation ? Eigen::Vector3f(raw / 32767.0f) : Eigen::Vector3f(raw * kMetresPerUnit);
    part.sequence = frame.data[6];
    part.status = frame.data[7];
    return part;
}

CanTrackerProtocol::CanTrackerProtocol(std::uint32_t base_id, int highest_tracker)
    : base_id_(base_id),
      cycle_(std::min(highest_tracker, kMaxTrackers - 1))
{
}

void CanTrackerProtocol::reset()
{
    cycle_.reset();
    pending_.fill({});
}

void CanTrackerProtocol::feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns)
{
    can_frame frame{};
    if (message.size() != sizeof frame) {
        ++malformed_;
        return;
    }
    std::memcpy(&frame, message.data(), sizeof frame);
    const Result<Part> part = parse_frame(frame, base_id_);
    if (!part) {
        ++malformed_;
        return;
    }
    Pending& p = pending_[part->tracker];
    if (part->orientation) {
        p.orientation = *part;
        p.has_orientation = true;
    } else {
        p.position = *part;
        p.has_position = true;
    }
    if (!p.has_position || !p.has_orientation || p.position.sequence != p.orientation.sequence) return;
    const std::uint8_t sequence = p.position.sequence;
    const bool gap = p.last_sequence >= 0 && sequence != static_cast<std::uint8_t>(p.last_sequence + 1);
    p.last_sequence = sequence;
    if (gap) ++gaps_;
    p.has_position = p.has_orientation = false;
    const float vector_norm = p.orientation.xyz.squaredNorm();
    const bool unit = vector_norm <= 1.0f + 1e-3f;
    SensorReading reading;
    reading.present = true;
    reading.valid = unit && !gap && p.position.status == static_cast<std::uint8_t>(SampleStatus::Tracking);
    reading.pose.position = p.position.xyz;
    const Eigen::Vector3f v = p.orientation.xyz;
    reading.pose.orientation =
        unit ? Eigen::Quaternionf(std::sqrt(std::max(0.0f, 1.0f - vector_norm)), v.x(), v.y(), v.z()).normalized()
             : Eigen::Quaternionf::Identity();
    cycle_.add(part->tracker, reading, timestamp_ns);
}

}  // namespace relia::drivers::can_tracker
