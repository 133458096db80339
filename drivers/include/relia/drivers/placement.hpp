// SPDX-License-Identifier: Apache-2.0
// Where a device's sensors go: which sensor feeds which tracker role, and
// where the device's origin is in the room. Turning a device frame into a
// tracker frame is a pure function, so every driver does it the same way.
#pragma once

#include "relia/core/tracker_source.hpp"
#include "relia/drivers/protocol.hpp"

#include <array>

namespace relia::drivers {

struct Placement {
    // The device's origin and axes in the room: world = base * device.
    RigidPose base;
    // The device sensor that feeds each tracker role; -1 for none.
    std::array<int, kTrackerRoleCount> sensor_of_role{-1, -1, -1, -1};
    // How far from its own origin the device measures at all (a magnetic
    // field's reach, metres): a reading farther off is corrupt bytes. Not the
    // play space's limit, which the model's input stage applies to every
    // source alike (kDefaultMaxTrackerDistance).
    float device_range = 10.0f;

    int highest_sensor() const;
};

// The tracker frame for a device frame. A role is valid only when its sensor
// was present and valid in `device`, finite, within device_range, and its
// quaternion is a unit one; a present, valid reading the rule refuses has
// its cause in `out.refusals`, for reliad to count.
void place(const Placement& placement, const SensorFrame& device, std::uint64_t sequence, TrackerFrame& out);

// A frame in which every tracker is invalid: what a source reports when its
// device went silent or away, so trackers go lost instead of freezing.
void mark_all_invalid(TrackerFrame& frame, std::int64_t timestamp_ns, std::uint64_t sequence);

}  // namespace relia::drivers
