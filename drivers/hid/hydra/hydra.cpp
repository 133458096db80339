// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/hid/hydra.hpp"

#include "relia/drivers/axes.hpp"

#include <algorithm>

namespace relia::drivers::hydra {
namespace {

constexpr std::size_t kSequenceOffset = 7;
constexpr std::size_t kControllerOffset[kControllerCount] = {8, 30};

Controller parse_controller(const std::uint8_t* block)
{
    Controller c;
    const Eigen::Vector3f raw(read_i16(block), read_i16(block + 2), read_i16(block + 4));
    // Raw (p0, p1, p2) into project axes as (p0, -p2, p1), as open-source drivers map it.
    c.pose.position = Eigen::Vector3f(raw.x(), -raw.z(), raw.y()) * 0.001f;
    const Eigen::Quaternionf q(read_i16(block + 6) / 32768.0f, read_i16(block + 8) / 32768.0f,
                               -read_i16(block + 10) / 32768.0f, -read_i16(block + 12) / 32768.0f);
    c.plausible = is_unit_quaternion(q);
    c.pose.orientation = c.plausible ? q.normalized() : Eigen::Quaternionf::Identity();
    c.buttons = block[14];
    c.stick_x = read_i16(block + 15) / 32768.0f;
    c.stick_y = read_i16(block + 17) / 32768.0f;
    c.trigger = block[19] / 255.0f;
    return c;
}

}  // namespace

Result<Report> parse_report(std::span<const std::uint8_t> bytes)
{
    if (bytes.size() != kReportSize)
        return Error{"Razer Hydra input report of " + std::to_string(bytes.size()) + " bytes, expected " +
                     std::to_string(kReportSize)};
    Report report;
    report.sequence = bytes[kSequenceOffset];
    for (int c = 0; c < kControllerCount; ++c)
        report.controllers[c] = parse_controller(bytes.data() + kControllerOffset[c]);
    return report;
}

std::array<std::uint8_t, kFeatureSize> mode_report(bool motion)
{
    std::array<std::uint8_t, kFeatureSize> report{};
    report[6] = 0x01;
    report[8] = 0x04;
    report[9] = motion ? 0x03 : 0x00;
    report[89] = motion ? 0x06 : 0x05;
    return report;
}

Eigen::Vector3f Hemisphere::resolve(const Eigen::Vector3f& position)
{
    Eigen::Vector3f resolved = position;
    if (previous_) {
        if ((position + *previous_).squaredNorm() < (position - *previous_).squaredNorm()) resolved = -position;
    } else if (position.y() < 0) {
        resolved = -position;
    }
    previous_ = resolved;
    return resolved;
}

Status HydraProtocol::start(Link& link)
{
    const std::array<std::uint8_t, kFeatureSize> motion = mode_report(true);
    if (Status s = link.set_feature(motion); !s) return s;
    // As other drivers do: read the feature back. Its content is not documented.
    std::array<std::uint8_t, kFeatureSize> answer{};
    (void)link.get_feature(answer);
    return Ok{};
}

void HydraProtocol::stop(Link& link) { (void)link.set_feature(mode_report(false)); }

void HydraProtocol::reset()
{
    pending_ = false;
    last_sequence_.reset();
    for (Hemisphere& h : hemispheres_) h.reset();
}

void HydraProtocol::feed(std::span<const std::uint8_t> message, std::int64_t timestamp_ns)
{
    size_ = message.size();
    std::copy_n(message.begin(), std::min(message.size(), report_.size()), report_.begin());
    timestamp_ns_ = timestamp_ns;
    pending_ = true;
}

std::string HydraProtocol::diagnostics() const
{
    return std::to_string(malformed_) + " malformed reports, " + std::to_string(gaps_) + " sequence gaps";
}

bool HydraProtocol::next(SensorFrame& frame)
{
    if (!pending_) return false;
    pending_ = false;
    frame.clear(timestamp_ns_);
    if (size_ != kReportSize) {
        ++malformed_;
        return true;  // a tick without trustworthy data: both controllers invalid
    }
    const Result<Report> report = parse_report(report_);  // the size is right: it parses
    const bool gap = last_sequence_ && report->sequence != static_cast<std::uint8_t>(*last_sequence_ + 1);
    if (gap) ++gaps_;
    last_sequence_ = report->sequence;
    for (int c = 0; c < kControllerCount; ++c) {
        const Controller& controller = report->controllers[c];
        SensorReading& reading = frame.sensors[c];
        reading.present = true;
        reading.valid = controller.plausible && !gap;
        reading.pose = controller.pose;
        if (controller.plausible) reading.pose.position = hemispheres_[c].resolve(controller.pose.position);
    }
    return true;
}

}  // namespace relia::drivers::hydra
