// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/devices.hpp"

#include "relia/drivers/can/can_link.hpp"
#include "relia/drivers/can/can_tracker.hpp"
#include "relia/drivers/device_recording.hpp"
#include "relia/drivers/hid/hidapi_link.hpp"
#include "relia/drivers/hid/hydra.hpp"
#include "relia/drivers/hid/wintracker.hpp"
#include "relia/drivers/usb/latus.hpp"
#include "relia/drivers/usb/libusb_link.hpp"

#include <fstream>

namespace relia::drivers {
namespace {

hid::HidTarget hid_target(DeviceKind kind, const std::string& path)
{
    if (kind == DeviceKind::Hydra) return {"Razer Hydra", hydra::kVendorId, hydra::kProductId, 0, 1, path};
    return {"WintrackerIII", wintracker::kVendorId, wintracker::kProductId, -1, -1, path};
}

usb::UsbTarget latus_target(const std::string& port)
{
    return {"Polhemus Liberty Latus",
            latus::kVendorId,
            latus::kProductId,
            0,
            latus::kEndpointIn,
            latus::kEndpointOut,
            port};
}

std::vector<std::string> can_interfaces()
{
    std::vector<std::string> found;
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator("/sys/class/net", error)) {
        std::ifstream type(entry.path() / "type");
        int arp_type = 0;
        if (type >> arp_type && arp_type == 280) found.push_back(entry.path().filename());  // ARPHRD_CAN
    }
    return found;
}

// The one table of devices: everything the daemon and the CLI need to know
// about each kind, in kDeviceKinds order.
struct DeviceDescriptor {
    DeviceKind kind;
    std::string_view name;         // in configurations and recordings
    std::string_view description;  // for people
    SensorRange sensors;
    std::array<int, kTrackerRoleCount> default_sensors;  // head, left hand, right hand, pelvis; -1: none
    std::unique_ptr<Protocol> (*make_protocol)(const DeviceOptions& options, int highest_sensor);
    Connector (*connector)(const DeviceOptions& options);
};

Connector hid_connector(const DeviceOptions& options)
{
    return [target = hid_target(options.kind, options.where)] { return hid::connect(target); };
}

const std::array<DeviceDescriptor, kDeviceKinds.size()> kDevices = {{
    {DeviceKind::Hydra,
     "hydra",
     "Razer Hydra (USB HID 1532:0300)",
     {0, hydra::kControllerCount - 1},
     {-1, 0, 1, -1},
     [](const DeviceOptions&, int) -> std::unique_ptr<Protocol> { return std::make_unique<hydra::HydraProtocol>(); },
     hid_connector},
    {DeviceKind::Wintracker,
     "wintracker",
     "VR-Space WintrackerIII (USB HID 09d9:64df)",
     {0, wintracker::kSensorCount - 1},
     {0, 1, 2, -1},
     [](const DeviceOptions&, int highest) -> std::unique_ptr<Protocol> {
         return std::make_unique<wintracker::WintrackerProtocol>(highest);
     },
     hid_connector},
    {DeviceKind::Latus,
     "latus",
     "Polhemus Liberty Latus (USB 0f44:ff20)",
     {1, latus::kMaxStation},
     {1, 2, 3, -1},
     [](const DeviceOptions&, int highest) -> std::unique_ptr<Protocol> {
         return std::make_unique<latus::LatusProtocol>(highest);
     },
     [](const DeviceOptions& options) -> Connector {
         return [target = latus_target(options.where)] { return usb::connect(target); };
     }},
    {DeviceKind::Can,
     "can",
     "CAN trackers (Relia CAN tracker protocol 1, SocketCAN)",
     {0, can_tracker::kMaxTrackers - 1},
     {0, 1, 2, 3},
     [](const DeviceOptions& options, int highest) -> std::unique_ptr<Protocol> {
         return std::make_unique<can_tracker::CanTrackerProtocol>(options.can_base_id, highest);
     },
     [](const DeviceOptions& options) -> Connector {
         return [interface = options.where.empty() ? std::string("can0") : options.where] {
             return can::connect_socketcan(interface);
         };
     }},
}};

const DeviceDescriptor& descriptor(DeviceKind kind) { return kDevices[static_cast<std::size_t>(kind)]; }

}  // namespace

std::string_view device_kind_name(DeviceKind kind) { return descriptor(kind).name; }

std::optional<DeviceKind> device_kind_named(std::string_view name)
{
    for (const DeviceDescriptor& device : kDevices)
        if (device.name == name) return device.kind;
    return std::nullopt;
}

std::string_view device_description(DeviceKind kind) { return descriptor(kind).description; }

SensorRange sensor_range(DeviceKind kind) { return descriptor(kind).sensors; }

std::array<int, kTrackerRoleCount> default_sensors(DeviceKind kind) { return descriptor(kind).default_sensors; }

std::unique_ptr<Protocol> make_protocol(const DeviceOptions& options)
{
    return descriptor(options.kind).make_protocol(options, std::max(0, options.placement.highest_sensor()));
}

Connector device_connector(const DeviceOptions& options) { return descriptor(options.kind).connector(options); }

Result<std::unique_ptr<DeviceDriver>> make_device_driver(std::string name, const DeviceOptions& options)
{
    Connector connector;
    if (options.recording.empty()) {
        connector = device_connector(options);
    } else {
        Result<DeviceRecording> recording = read_device_recording(options.recording);
        if (!recording) return recording.error();
        if (recording->device != device_kind_name(options.kind))
            return Error{options.recording.string() + ": records a \"" + recording->device + "\" device, not a \"" +
                         std::string(device_kind_name(options.kind)) + "\""};
        auto link = std::make_shared<std::unique_ptr<Link>>(std::make_unique<RecordedLink>(
            std::move(*recording), "recording " + options.recording.filename().string(),
            options.recording_paced ? RecordedLink::Pacing::Recorded : RecordedLink::Pacing::AsFastAsPossible));
        connector = [link] {
            if (!*link) return Connection{nullptr, {DeviceState::Finished, "the recorded session ended"}};
            return Connection{std::move(*link), {DeviceState::Lost, "recording opened"}};
        };
    }
    return std::make_unique<DeviceDriver>(std::move(name), make_protocol(options), std::move(connector),
                                          options.placement, options.timings);
}

std::vector<PresentDevice> find_present_devices()
{
    std::vector<PresentDevice> present;
    for (DeviceKind kind : {DeviceKind::Hydra, DeviceKind::Wintracker}) {
        const hid::HidTarget target = hid_target(kind, "");
        for (const hid::HidDevice& d : hid::enumerate(target.vendor_id, target.product_id)) {
            if (target.data_interface >= 0 && d.interface_number != target.data_interface) continue;
            PresentDevice device{kind, d.path, d.product, false, ""};
            Result<std::unique_ptr<hid::HidapiLink>> link = hid::HidapiLink::open(d.path, d.path);
            device.usable = link.ok();
            if (!link) device.problem = link.error().message;  // the node, and why it cannot be opened
            present.push_back(std::move(device));
        }
    }
    for (const usb::UsbDevice& d : usb::enumerate(latus::kVendorId, latus::kProductId)) {
        PresentDevice device{DeviceKind::Latus, d.port, "", false, ""};
        const Connection connection = usb::connect(latus_target(d.port));
        device.usable = connection.link != nullptr;
        if (!device.usable) device.problem = connection.status.message;
        present.push_back(std::move(device));
    }
    for (const std::string& interface : can_interfaces()) {
        const Connection connection = can::connect_socketcan(interface);
        present.push_back({DeviceKind::Can, interface, "", connection.link != nullptr,
                           connection.link ? "" : connection.status.message});
    }
    return present;
}

}  // namespace relia::drivers
