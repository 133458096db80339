// SPDX-License-Identifier: Apache-2.0
// The supported tracking devices: building a driver for one from options,
// and finding the ones that are plugged in (`relia devices`).
#pragma once

#include "relia/drivers/device_driver.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relia::drivers {

enum class DeviceKind : std::uint8_t { Hydra, Wintracker, Latus, Can };
inline constexpr std::array<DeviceKind, 4> kDeviceKinds = {DeviceKind::Hydra, DeviceKind::Wintracker, DeviceKind::Latus,
                                                           DeviceKind::Can};

std::string_view device_kind_name(DeviceKind kind);  // "hydra", "wintracker", "latus", "can"
std::optional<DeviceKind> device_kind_named(std::string_view name);
std::string_view device_description(DeviceKind kind);  // "Razer Hydra (USB HID 1532:0300)"

// The sensor numbers a device has: Hydra controllers 0-1, WintrackerIII
// sensors 0-2, Latus stations 1-15, CAN trackers 0-15.
struct SensorRange {
    int first, last;
};
SensorRange sensor_range(DeviceKind kind);

// The usual sensor for each role (-1: none): Hydra controllers 0 and 1 in
// the left and right hand; WintrackerIII sensors 0-2 and Latus stations 1-3
// on head, left and right hand; CAN trackers 0-3 on head, hands and pelvis.
std::array<int, kTrackerRoleCount> default_sensors(DeviceKind kind);

struct DeviceOptions {
    DeviceKind kind = DeviceKind::Hydra;
    // Which one: a hidraw node (hydra, wintracker), a USB port such as "1-4"
    // (latus), the CAN interface (can; default "can0"). "" = the first found.
    std::string where;
    std::uint32_t can_base_id = 0x300;
    Placement placement;
    // Replay this recorded session (relia record-device) instead of the device.
    std::filesystem::path recording;
    bool recording_paced = true;
    DriverTimings timings;
};

std::unique_ptr<Protocol> make_protocol(const DeviceOptions& options);
Result<std::unique_ptr<DeviceDriver>> make_device_driver(std::string name, const DeviceOptions& options);
// How DeviceDriver reaches the real device (not a recording).
Connector device_connector(const DeviceOptions& options);

struct PresentDevice {
    DeviceKind kind;
    std::string where;    // node, port or interface
    std::string product;  // as the device names itself, when it does
    bool usable = false;  // it could be opened
    std::string problem;  // why not, and what to do
};

// Every supported device that is plugged in (or CAN interface that exists),
// opened briefly to tell whether the daemon could use it.
std::vector<PresentDevice> find_present_devices();

}  // namespace relia::drivers
