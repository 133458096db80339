// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/device_recording.hpp"

#include "relia/core/file_io.hpp"

#include <linux/can.h>

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <thread>

namespace relia::drivers {
namespace {

constexpr std::string_view kHeader = "# relia device recording ";
constexpr std::string_view kDeviceLine = "# device ";
constexpr std::int64_t kMaxSeconds = 9'000'000'000;

int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

bool parse_hex(std::string_view text, std::vector<std::uint8_t>& out)
{
    if (text.size() % 2) return false;
    out.clear();
    for (std::size_t i = 0; i < text.size(); i += 2) {
        const int hi = hex_digit(text[i]), lo = hex_digit(text[i + 1]);
        if (hi < 0 || lo < 0) return false;
        out.push_back(static_cast<std::uint8_t>(hi * 16 + lo));
    }
    return true;
}

// "301#0102..." (candump): the bytes of a struct can_frame.
bool parse_candump_frame(std::string_view text, std::vector<std::uint8_t>& out)
{
    const std::size_t hash = text.find('#');
    if (hash == std::string_view::npos || hash == 0 || hash > 8) return false;
    std::uint32_t id = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + hash, id, 16);
    if (ec != std::errc() || end != text.data() + hash) return false;
    std::vector<std::uint8_t> data;
    if (!parse_hex(text.substr(hash + 1), data) || data.size() > CAN_MAX_DLEN) return false;
    can_frame frame{};
    frame.can_id = hash > 3 ? (id | CAN_EFF_FLAG) : id;
    frame.len = static_cast<std::uint8_t>(data.size());
    if (!data.empty()) std::memcpy(frame.data, data.data(), data.size());
    out.assign(reinterpret_cast<const std::uint8_t*>(&frame),
               reinterpret_cast<const std::uint8_t*>(&frame) + sizeof frame);
    return true;
}

// "(1702450000.123456)"
bool parse_time(std::string_view text, std::int64_t& time_us)
{
    if (text.size() < 4 || text.front() != '(' || text.back() != ')') return false;
    text = text.substr(1, text.size() - 2);
    const std::size_t dot = text.find('.');
    if (dot == std::string_view::npos || text.size() - dot - 1 != 6) return false;
    std::int64_t seconds = 0, micros = 0;
    const auto a = std::from_chars(text.data(), text.data() + dot, seconds);
    const auto b = std::from_chars(text.data() + dot + 1, text.data() + text.size(), micros);
    if (a.ec != std::errc() || a.ptr != text.data() + dot || b.ec != std::errc() || b.ptr != text.data() + text.size())
        return false;
    // Far beyond any real clock, and keeps time differences in nanoseconds within 64 bits.
    if (seconds < 0 || seconds > kMaxSeconds) return false;
    time_us = seconds * 1'000'000 + micros;
    return true;
}

std::vector<std::string_view> split_words(std::string_view line)
{
    std::vector<std::string_view> words;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
        const std::size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
        if (i > start) words.push_back(line.substr(start, i - start));
    }
    return words;
}

std::int64_t realtime_minus_monotonic_ns()
{
    timespec real{}, mono{};
    clock_gettime(CLOCK_REALTIME, &real);
    clock_gettime(CLOCK_MONOTONIC, &mono);
    return (static_cast<std::int64_t>(real.tv_sec) - mono.tv_sec) * 1'000'000'000 + (real.tv_nsec - mono.tv_nsec);
}

}  // namespace

Result<DeviceRecording> parse_device_recording(std::string_view text, const std::string& name)
{
    DeviceRecording recording;
    int line_number = 0;
    while (!text.empty()) {
        const std::size_t end = text.find('\n');
        const std::string_view line = text.substr(0, end);
        text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
        ++line_number;
        const auto fail = [&](const std::string& what) {
            return Error{name + ":" + std::to_string(line_number) + ": " + what};
        };
        if (line.starts_with(kHeader)) {
            int version = 0;
            const std::string_view v = line.substr(kHeader.size());
            const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), version);
            if (ec != std::errc()) return fail("bad version in \"" + std::string(line) + "\"");
            if (version > kDeviceRecordingVersion)
                return fail("recording format " + std::to_string(version) + " is newer than this Relia reads (" +
                            std::to_string(kDeviceRecordingVersion) + "); update Relia");
            continue;
        }
        if (line.starts_with(kDeviceLine)) {
            const std::vector<std::string_view> device = split_words(line.substr(kDeviceLine.size()));
            if (device.size() != 1) return fail("expected '# device NAME'");
            recording.device = std::string(device[0]);
            continue;
        }
        const std::vector<std::string_view> words = split_words(line);
        if (words.empty() || words[0].starts_with("#")) continue;
        RecordedMessage message;
        if (!parse_time(words[0], message.time_us))
            return fail("expected a time such as (1702450000.123456), got \"" + std::string(words[0]) + "\"");
        const bool candump = words.size() == 3 && parse_candump_frame(words[2], message.bytes);
        if (candump && recording.device.empty()) recording.device = "can";
        if (!candump && !(words.size() == 2 && parse_hex(words[1], message.bytes)))
            return fail("expected hex bytes or a candump frame (IFACE ID#DATA) after the time");
        if (!recording.messages.empty() && message.time_us < recording.messages.back().time_us)
            return fail("time goes backwards");
        recording.messages.push_back(std::move(message));
    }
    if (recording.device.empty()) return Error{name + ": no '# device NAME' line: which device sent this?"};
    return recording;
}

Result<DeviceRecording> read_device_recording(const std::filesystem::path& file)
{
    Result<std::vector<std::byte>> bytes = read_file(file);
    if (!bytes) return bytes.error();
    return parse_device_recording(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()),
                                  file.string());
}

DeviceRecordingWriter::DeviceRecordingWriter(std::ofstream out, std::filesystem::path file, std::string can_interface)
    : out_(std::move(out)),
      file_(std::move(file)),
      can_interface_(std::move(can_interface)),
      realtime_offset_ns_(realtime_minus_monotonic_ns())
{
}

Result<DeviceRecordingWriter> DeviceRecordingWriter::create(const std::filesystem::path& file,
                                                            const std::string& device, const std::string& can_interface)
{
    std::ofstream out(file, std::ios::trunc);
    if (!out) return Error{file.string() + ": cannot create: " + std::strerror(errno)};
    out << kHeader << kDeviceRecordingVersion << '\n' << kDeviceLine << device << '\n';
    return DeviceRecordingWriter(std::move(out), file, can_interface);
}

void DeviceRecordingWriter::add(std::span<const std::uint8_t> message, std::int64_t timestamp_ns)
{
    static constexpr char kDigits[] = "0123456789abcdef";
    const std::int64_t us = (timestamp_ns + realtime_offset_ns_) / 1000;
    char time[40];
    std::snprintf(time, sizeof time, "(%lld.%06lld) ", static_cast<long long>(us / 1'000'000),
                  static_cast<long long>(us % 1'000'000));
    out_ << time;
    std::span<const std::uint8_t> hex = message;
    if (!can_interface_.empty() && message.size() == sizeof(can_frame)) {
        can_frame frame;
        std::memcpy(&frame, message.data(), sizeof frame);
        char id[16];
        if (frame.can_id & CAN_EFF_FLAG)
            std::snprintf(id, sizeof id, "%08X#", frame.can_id & CAN_EFF_MASK);
        else
            std::snprintf(id, sizeof id, "%03X#", frame.can_id & CAN_SFF_MASK);
        out_ << can_interface_ << ' ' << id;
        hex = message.subspan(offsetof(can_frame, data), std::min<std::size_t>(frame.len, CAN_MAX_DLEN));
    }
    for (std::uint8_t b : hex) out_ << kDigits[b >> 4] << kDigits[b & 15];
    out_ << '\n';
    ++count_;
}

Status DeviceRecordingWriter::close()
{
    out_.close();
    if (!out_) return Error{file_.string() + ": write failed: " + std::strerror(errno)};
    return Ok{};
}

RecordedLink::RecordedLink(DeviceRecording recording, std::string name, Pacing pacing)
    : recording_(std::move(recording)),
      name_(std::move(name)),
      pacing_(pacing)
{
}

ReadResult RecordedLink::read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout)
{
    if (next_ >= recording_.messages.size()) return {ReadStatus::Ended, 0};
    const RecordedMessage& message = recording_.messages[next_];
    if (pacing_ == Pacing::Recorded) {
        const std::int64_t now = monotonic_now_ns();
        if (next_ == 0) start_ns_ = now;
        const std::int64_t due = start_ns_ + (message.time_us - recording_.messages.front().time_us) * 1000;
        if (due > now) {
            const std::int64_t wait = std::min<std::int64_t>(due - now, std::chrono::nanoseconds(timeout).count());
            std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
            if (due > now + wait) return {ReadStatus::Timeout, 0};
        }
    }
    const std::size_t size = std::min(buffer.size(), message.bytes.size());
    std::copy_n(message.bytes.begin(), size, buffer.begin());
    ++next_;
    return {ReadStatus::Data, size};
}

}  // namespace relia::drivers
