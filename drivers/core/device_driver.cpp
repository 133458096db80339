// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/device_driver.hpp"

#include <algorithm>
#include <thread>

namespace relia::drivers {
namespace {

std::int64_t to_ns(std::chrono::milliseconds ms) { return std::chrono::nanoseconds(ms).count(); }

}  // namespace

DeviceDriver::DeviceDriver(std::string name, std::unique_ptr<Protocol> protocol, Connector connector,
                           const Placement& placement, const DriverTimings& timings)
    : name_(std::move(name)),
      protocol_(std::move(protocol)),
      connector_(std::move(connector)),
      placement_(placement),
      timings_(timings),
      buffer_(protocol_->read_size())
{
    status_ = {DeviceState::Lost, "looking for the " + std::string(protocol_->device_name())};
}

DeviceDriver::~DeviceDriver()
{
    if (link_) protocol_->stop(*link_);
}

void DeviceDriver::set_status(DeviceState state, std::string message)
{
    status_.state = state;
    status_.message = std::move(message);
}

void DeviceDriver::connect(std::int64_t now)
{
    next_connect_ns_ = now + to_ns(timings_.retry_interval);
    Connection connection = connector_();
    if (!connection.link) {
        status_ = std::move(connection.status);
        return;
    }
    link_ = std::move(connection.link);
    protocol_->reset();
    send_start(now);
}

void DeviceDriver::send_start(std::int64_t now)
{
    const Status started = protocol_->start(*link_);
    if (!started) {
        disconnect(std::string(protocol_->device_name()) + " at " + link_->describe() +
                   " did not accept the start commands: " + started.error().message);
        status_.state = DeviceState::Error;
        return;
    }
    phase_ = Phase::Starting;
    started_ns_ = now;
    set_status(DeviceState::Lost,
               std::string(protocol_->device_name()) + " at " + link_->describe() + ": opened, waiting for data");
}

void DeviceDriver::disconnect(std::string why)
{
    link_.reset();
    phase_ = Phase::Closed;
    set_status(DeviceState::Lost, std::move(why));
}

bool DeviceDriver::check_silence(std::int64_t now, TrackerFrame& frame)
{
    if (phase_ == Phase::Starting) {
        if (now - started_ns_ > to_ns(protocol_->restart_interval())) send_start(now);
        return false;
    }
    const std::int64_t silent_for = now - last_message_ns_;
    if (silent_for > to_ns(timings_.silent_after)) {
        send_start(now);
        if (link_)
            status_.message = std::string(protocol_->device_name()) + " at " + link_->describe() +
                              " stopped sending; sent the start commands again";
        return false;
    }
    if (silent_for > to_ns(timings_.stale_after) && !stale_reported_) {
        stale_reported_ = true;
        mark_all_invalid(frame, now, sequence_++);
        return true;
    }
    return false;
}

PollResult DeviceDriver::poll(TrackerFrame& frame, std::chrono::nanoseconds timeout)
{
    const std::int64_t deadline = monotonic_now_ns() + timeout.count();
    for (bool has_read = false;; has_read = true) {
        if (protocol_->next(sensor_frame_)) {
            place(placement_, sensor_frame_, sequence_++, frame);
            return PollResult::Frame;
        }
        if (ended_) return PollResult::Finished;
        const std::int64_t now = monotonic_now_ns();
        if (has_read && now >= deadline) return PollResult::Timeout;
        if (!link_) {
            if (now >= next_connect_ns_) {
                connect(now);
                if (link_) continue;
            }
            if (now >= deadline) return PollResult::Timeout;
            std::this_thread::sleep_for(std::chrono::nanoseconds(std::min(deadline, next_connect_ns_) - now));
            continue;
        }
        // At most 20 ms per read, so silence is noticed on time.
        const std::int64_t wait_ns = std::clamp<std::int64_t>(deadline - now, 0, 20'000'000);
        const ReadResult read = link_->read(buffer_, std::chrono::milliseconds((wait_ns + 999'999) / 1'000'000));
        const std::int64_t after = monotonic_now_ns();
        switch (read.status) {
            case ReadStatus::Data: {
                const std::span<const std::uint8_t> message(buffer_.data(), read.size);
                if (tap_) tap_(message, after);
                protocol_->feed(message, after);
                last_message_ns_ = after;
                stale_reported_ = false;
                if (phase_ != Phase::Streaming) {
                    phase_ = Phase::Streaming;
                    set_status(DeviceState::Connected,
                               std::string(protocol_->device_name()) + " at " + link_->describe() + ": streaming");
                }
                break;
            }
            case ReadStatus::Timeout:
                if (check_silence(after, frame)) return PollResult::Frame;
                break;
            case ReadStatus::Disconnected:
            case ReadStatus::Failed: {
                const bool unplugged = read.status == ReadStatus::Disconnected;
                disconnect(std::string(protocol_->device_name()) + " at " + link_->describe() +
                           (unplugged ? " was unplugged; waiting for it to come back" : ": read failed; reopening it"));
                next_connect_ns_ = after + to_ns(timings_.retry_interval);
                mark_all_invalid(frame, after, sequence_++);
                return PollResult::Frame;
            }
            case ReadStatus::Ended:
                ended_ = true;
                link_.reset();
                set_status(DeviceState::Finished, "the recorded session ended");
                return PollResult::Finished;
        }
    }
}

}  // namespace relia::drivers
