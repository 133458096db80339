// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/hid/wintracker.hpp"

#include "relia/drivers/axes.hpp"

namespace relia::drivers::wintracker {

Result<Record> parse_report(std::span<const std::uint8_t> bytes)
{
    if (bytes.size() != kReportSize)
        return Error{"WintrackerIII report of " + std::to_string(bytes.size()) + " bytes, expected " +
                     std::to_string(kReportSize)};
    if (bytes[1] < '0' || bytes[1] >= '0' + kSensorCount)
        return Error{"WintrackerIII report: byte 1 (sensor) is " + std::to_string(bytes[1]) + ", expected '0' to '2'"};
    Record record;
    record.type = bytes[0];
    record.sensor = bytes[1] - '0';
    const std::uint8_t* p = bytes.data() + 2;
    const Eigen::Vector3f position(read_i16(p), read_i16(p + 2), read_i16(p + 4));
    record.angles_deg = Eigen::Vector3f(read_i16(p + 6), read_i16(p + 8), read_i16(p + 10)) * 0.1f;
    const Eigen::Quaternionf q(read_i16(p + 12) / 10000.0f, read_i16(p + 14) / 10000.0f, read_i16(p + 16) / 10000.0f,
                               read_i16(p + 18) / 10000.0f);
    record.plausible = is_unit_quaternion(q);
    record.pose = from_polhemus_axes(position * 1e-4f, record.plausible ? q : Eigen::Quaternionf::Identity());
    return record;
}

std::array<std::uint8_t, 7> enable_command(const std::array<bool, kSensorCount>& enabled)
{
    return {0,
            'S',
            'A',
            static_cast<std::uint8_t>(enabled[0] ? '1' : '0'),
            static_cast<std::uint8_t>(enabled[1] ? '1' : '0'),
            static_cast<std::uint8_t>(enabled[2] ? '1' : '0'),
            '\n'};
}

std::array<std::uint8_t, 5> hemisphere_command() { return {0, 'S', 'H', 'U', '\n'}; }

WintrackerProtocol::WintrackerProtocol(int highest_sensor)
    : highest_(std::min(highest_sensor, kSensorCount - 1)),
      cycle_(highest_)
{
}

Status WintrackerProtocol::start(Link& link)
{
    std::array<bool, kSensorCount> enabled{};
    for (int s = 0; s <= highest_; ++s) enabled[s] = true;
    if (Status s = link.write(enable_command(enabled)); !s) return s;
    return link.write(hemisphere_command());
}

void WintrackerProtocol::feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns)
{
    const Result<Record> record = parse_report(message);
    if (!record) {
        ++malformed_;
        return;
    }
    cycle_.add(record->sensor, {record->pose, true, record->plausible}, timestamp_ns);
}

}  // namespace relia::drivers::wintracker
