// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/usb/libusb_link.hpp"

#include "relia/drivers/permissions.hpp"

#include <libusb.h>

#include <cstdio>

namespace relia::drivers::usb {
namespace {

using Context = std::unique_ptr<libusb_context, ContextClose>;

std::string port_path(libusb_device* device)
{
    std::uint8_t ports[8];
    const int depth = libusb_get_port_numbers(device, ports, sizeof ports);
    std::string path = std::to_string(libusb_get_bus_number(device));
    for (int i = 0; i < depth; ++i) path += (i == 0 ? "-" : ".") + std::to_string(ports[i]);
    return path;
}

std::string node_of(libusb_device* device)
{
    char node[32];
    std::snprintf(node, sizeof node, "/dev/bus/usb/%03d/%03d", libusb_get_bus_number(device),
                  libusb_get_device_address(device));
    return node;
}

Context make_context(std::string& error)
{
    libusb_context* context = nullptr;
    if (const int r = libusb_init(&context); r != 0) {
        error = std::string("libusb_init failed: ") + libusb_strerror(r);
        return nullptr;
    }
    return Context(context);
}

// Calls `visit(device, descriptor)` for every device with the ids.
template <class Visit>
void for_each_device(libusb_context* context, std::uint16_t vendor_id, std::uint16_t product_id, Visit visit)
{
    libusb_device** list = nullptr;
    const ssize_t count = libusb_get_device_list(context, &list);
    for (ssize_t i = 0; i < count; ++i) {
        libusb_device_descriptor descriptor{};
        if (libusb_get_device_descriptor(list[i], &descriptor) != 0) continue;
        if (descriptor.idVendor == vendor_id && descriptor.idProduct == product_id && !visit(list[i])) break;
    }
    if (count >= 0) libusb_free_device_list(list, 1);
}

}  // namespace

void ContextClose::operator()(libusb_context* context) const { libusb_exit(context); }
void HandleClose::operator()(libusb_device_handle* handle) const { libusb_close(handle); }

std::vector<UsbDevice> enumerate(std::uint16_t vendor_id, std::uint16_t product_id)
{
    std::string error;
    Context context = make_context(error);
    std::vector<UsbDevice> found;
    if (!context) return found;
    for_each_device(context.get(), vendor_id, product_id, [&](libusb_device* device) {
        found.push_back({port_path(device), node_of(device), vendor_id, product_id});
        return true;
    });
    return found;
}

LibusbLink::LibusbLink(std::unique_ptr<libusb_context, ContextClose> context,
                       std::unique_ptr<libusb_device_handle, HandleClose> handle, const UsbTarget& target,
                       std::string port)
    : context_(std::move(context)),
      handle_(std::move(handle)),
      target_(target),
      port_(std::move(port))
{
}

LibusbLink::~LibusbLink() { libusb_release_interface(handle_.get(), target_.interface_number); }

ReadResult LibusbLink::read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout)
{
    int transferred = 0;
    const int r =
        libusb_bulk_transfer(handle_.get(), target_.endpoint_in, buffer.data(), static_cast<int>(buffer.size()),
                             &transferred, static_cast<unsigned>(std::max<long>(1, timeout.count())));
    if (transferred > 0) return {ReadStatus::Data, static_cast<std::size_t>(transferred)};
    if (r == 0 || r == LIBUSB_ERROR_TIMEOUT) return {ReadStatus::Timeout, 0};
    if (r == LIBUSB_ERROR_NO_DEVICE) return {ReadStatus::Disconnected, 0};
    return {ReadStatus::Failed, 0};
}

Status LibusbLink::write(std::span<const std::uint8_t> bytes)
{
    int transferred = 0;
    const int r = libusb_bulk_transfer(handle_.get(), target_.endpoint_out, const_cast<std::uint8_t*>(bytes.data()),
                                       static_cast<int>(bytes.size()), &transferred, 1000);
    if (r != 0 || transferred != static_cast<int>(bytes.size()))
        return Error{describe() + ": bulk OUT transfer failed: " + libusb_strerror(r)};
    return Ok{};
}

Connection connect(const UsbTarget& target)
{
    char id[16];
    std::snprintf(id, sizeof id, "%04x:%04x", target.vendor_id, target.product_id);
    const std::string what = target.name + " (USB " + id + ")";
    std::string error;
    Context context = make_context(error);
    if (!context) return {nullptr, {DeviceState::Error, what + ": " + error}};
    libusb_device* chosen = nullptr;
    for_each_device(context.get(), target.vendor_id, target.product_id, [&](libusb_device* device) {
        if (!target.port.empty() && port_path(device) != target.port) return true;
        chosen = libusb_ref_device(device);
        return false;
    });
    if (!chosen)
        return {nullptr,
                {DeviceState::Lost, what + (target.port.empty() ? "" : " at port " + target.port) +
                                        " is not connected; plug it in (it is picked up when it appears)"}};
    const std::string port = port_path(chosen), node = node_of(chosen);
    libusb_device_handle* raw = nullptr;
    const int opened = libusb_open(chosen, &raw);
    libusb_unref_device(chosen);
    if (opened != 0)
        return {nullptr,
                {DeviceState::Error, "found " + what + " but cannot open " + node + ": " +
                                         (opened == LIBUSB_ERROR_ACCESS ? describe_open_failure(node)
                                                                        : std::string(libusb_strerror(opened)))}};
    std::unique_ptr<libusb_device_handle, HandleClose> handle(raw);
    // The Latus has no kernel driver, but a generic one may have bound to it.
    if (libusb_kernel_driver_active(handle.get(), target.interface_number) == 1)
        libusb_detach_kernel_driver(handle.get(), target.interface_number);
    if (const int r = libusb_claim_interface(handle.get(), target.interface_number); r != 0)
        return {nullptr,
                {DeviceState::Error, what + " at " + node + ": cannot claim interface " +
                                         std::to_string(target.interface_number) + ": " + libusb_strerror(r) +
                                         (r == LIBUSB_ERROR_BUSY ? " (another program has it)" : "")}};
    return {std::make_unique<LibusbLink>(std::move(context), std::move(handle), target, port),
            {DeviceState::Lost, what + " opened"}};
}

}  // namespace relia::drivers::usb
