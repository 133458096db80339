// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/hid/hidapi_link.hpp"

#include "relia/drivers/permissions.hpp"

#include <hidapi/hidapi.h>

#include <cstdio>
#include <cwchar>
#include <mutex>

namespace relia::drivers::hid {
namespace {

void init_once()
{
    static std::once_flag once;
    std::call_once(once, [] { hid_init(); });
}

std::string narrow(const wchar_t* text)
{
    std::string out;
    for (; text && *text; ++text) out += *text < 128 ? static_cast<char>(*text) : '?';
    return out;
}

std::string last_error(hid_device* device) { return narrow(hid_error(device)); }

}  // namespace

std::vector<HidDevice> enumerate(std::uint16_t vendor_id, std::uint16_t product_id)
{
    init_once();
    std::vector<HidDevice> devices;
    hid_device_info* list = hid_enumerate(vendor_id, product_id);
    for (const hid_device_info* d = list; d; d = d->next)
        devices.push_back({d->path, d->vendor_id, d->product_id, d->interface_number, narrow(d->product_string),
                           narrow(d->serial_number)});
    hid_free_enumeration(list);
    return devices;
}

void HidClose::operator()(hid_device* device) const { hid_close(device); }

HidapiLink::HidapiLink(HidHandle data, HidHandle command, std::string data_path, std::string command_path)
    : data_(std::move(data)),
      command_(std::move(command)),
      data_path_(std::move(data_path)),
      command_path_(std::move(command_path))
{
}

Result<std::unique_ptr<HidapiLink>> HidapiLink::open(const std::string& data_path, const std::string& command_path)
{
    init_once();
    HidHandle data(hid_open_path(data_path.c_str()));
    if (!data) return Error{data_path + ": " + describe_open_failure(data_path)};
    HidHandle command;
    if (command_path != data_path) {
        command.reset(hid_open_path(command_path.c_str()));
        if (!command) return Error{command_path + ": " + describe_open_failure(command_path)};
    }
    return std::make_unique<HidapiLink>(std::move(data), std::move(command), data_path, command_path);
}

ReadResult HidapiLink::read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout)
{
    int n = hid_read_timeout(data_.get(), buffer.data(), buffer.size(), static_cast<int>(timeout.count()));
    if (n == 0 && command_) {
        // Some platforms number the interfaces the other way round: data
        // arriving on the command interface means the two are swapped.
        n = hid_read_timeout(command_.get(), buffer.data(), buffer.size(), 0);
        if (n > 0) {
            std::swap(data_, command_);
            std::swap(data_path_, command_path_);
        }
    }
    if (n < 0) return {ReadStatus::Disconnected, 0};  // hidraw reports an unplug as a failed read
    if (n == 0) return {ReadStatus::Timeout, 0};
    return {ReadStatus::Data, static_cast<std::size_t>(n)};
}

Status HidapiLink::write(std::span<const std::uint8_t> bytes)
{
    if (hid_write(commands(), bytes.data(), bytes.size()) < 0)
        return Error{data_path_ + ": output report failed: " + last_error(commands())};
    return Ok{};
}

Status HidapiLink::set_feature(std::span<const std::uint8_t> report)
{
    if (hid_send_feature_report(commands(), report.data(), report.size()) < 0)
        return Error{data_path_ + ": set feature report failed: " + last_error(commands())};
    return Ok{};
}

Result<std::size_t> HidapiLink::get_feature(std::span<std::uint8_t> report)
{
    const int n = hid_get_feature_report(commands(), report.data(), report.size());
    if (n < 0) return Error{data_path_ + ": get feature report failed: " + last_error(commands())};
    return static_cast<std::size_t>(n);
}

Connection connect(const HidTarget& target)
{
    const std::vector<HidDevice> found = enumerate(target.vendor_id, target.product_id);
    const HidDevice* data = nullptr;
    const HidDevice* command = nullptr;
    for (const HidDevice& d : found) {
        const bool is_data = target.data_interface < 0 || d.interface_number == target.data_interface;
        if (is_data && !data && (target.path.empty() || d.path == target.path)) data = &d;
        if (target.command_interface >= 0 && d.interface_number == target.command_interface && !command) command = &d;
    }
    char id[16];
    std::snprintf(id, sizeof id, "%04x:%04x", target.vendor_id, target.product_id);
    const std::string what = target.name + " (USB " + id + ")";
    if (!data || (target.command_interface >= 0 && !command))
        return {nullptr,
                {DeviceState::Lost, what + (target.path.empty() ? "" : " at " + target.path) +
                                        " is not connected; plug it in (it is picked up when it appears)"}};
    Result<std::unique_ptr<HidapiLink>> link = HidapiLink::open(data->path, command ? command->path : data->path);
    if (!link) return {nullptr, {DeviceState::Error, "found " + what + " but cannot open " + link.error().message}};
    return {std::move(*link), {DeviceState::Lost, what + " opened"}};
}

}  // namespace relia::drivers::hid
