// SPDX-License-Identifier: Apache-2.0
// A Link that a test scripts: what reads return, and what was written. Its
// state is shared, so the test keeps a handle after the driver owns the link.
#pragma once

#include "relia/drivers/link.hpp"

#include <deque>
#include <memory>
#include <mutex>
#include <vector>

namespace relia::test {

struct FakeDevice {
    std::mutex mutex;
    std::deque<std::vector<std::uint8_t>> pending;  // messages the next reads return
    bool unplugged = false;                         // reads say Disconnected
    std::vector<std::vector<std::uint8_t>> written, features_set;
    int opens = 0;

    void push(std::vector<std::uint8_t> message)
    {
        std::lock_guard lock(mutex);
        pending.push_back(std::move(message));
    }
};

class FakeLink final : public drivers::Link {
public:
    explicit FakeLink(std::shared_ptr<FakeDevice> device) : device_(std::move(device)) {}

    drivers::ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds) override
    {
        std::lock_guard lock(device_->mutex);
        if (device_->unplugged) return {drivers::ReadStatus::Disconnected, 0};
        if (device_->pending.empty()) return {drivers::ReadStatus::Timeout, 0};
        std::vector<std::uint8_t> message = std::move(device_->pending.front());
        device_->pending.pop_front();
        const std::size_t size = std::min(buffer.size(), message.size());
        std::copy_n(message.begin(), size, buffer.begin());
        return {drivers::ReadStatus::Data, size};
    }
    Status write(std::span<const std::uint8_t> bytes) override
    {
        std::lock_guard lock(device_->mutex);
        device_->written.emplace_back(bytes.begin(), bytes.end());
        return Ok{};
    }
    Status set_feature(std::span<const std::uint8_t> report) override
    {
        std::lock_guard lock(device_->mutex);
        device_->features_set.emplace_back(report.begin(), report.end());
        return Ok{};
    }
    Result<std::size_t> get_feature(std::span<std::uint8_t> report) override { return report.size(); }
    std::string describe() const override { return "fake"; }

private:
    std::shared_ptr<FakeDevice> device_;
};

// Opens the fake while it is plugged in.
inline drivers::Connector fake_connector(std::shared_ptr<FakeDevice> device)
{
    return [device] {
        std::lock_guard lock(device->mutex);
        if (device->unplugged) return drivers::Connection{nullptr, {DeviceState::Lost, "fake: not connected"}};
        ++device->opens;
        return drivers::Connection{std::make_unique<FakeLink>(device), {DeviceState::Lost, "opened"}};
    };
}

}  // namespace relia::test
