// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/placement.hpp"

#include <algorithm>

namespace relia::drivers {

int Placement::highest_sensor() const { return *std::max_element(sensor_of_role.begin(), sensor_of_role.end()); }

void place(const Placement& placement, const SensorFrame& device, std::uint64_t sequence, TrackerFrame& out)
{
    out.timestamp_ns = device.timestamp_ns;
    out.sequence = sequence;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        TrackerSample& sample = out.trackers[r];
        sample = {};
        out.refusals[r] = Refusal::None;
        const int sensor = placement.sensor_of_role[r];
        if (sensor < 0 || sensor >= kMaxSensors) continue;
        const SensorReading& reading = device.sensors[sensor];
        if (!reading.present || !reading.valid) continue;
        RigidPose pose = reading.pose;
        // A reading the one rule refuses is counted (by the source's thread), as the input stage's are.
        out.refusals[r] = check_plausible(pose, placement.device_range, Eigen::Vector3f::Zero());
        if (out.refusals[r] != Refusal::None) continue;
        sample.pose.position = placement.base.orientation * pose.position + placement.base.position;
        sample.pose.orientation = (placement.base.orientation * pose.orientation).normalized();
        sample.flags = kTrackerValid;
    }
}

void mark_all_invalid(TrackerFrame& frame, std::int64_t timestamp_ns, std::uint64_t sequence)
{
    frame.timestamp_ns = timestamp_ns;
    frame.sequence = sequence;
    frame.trackers.fill({});
    frame.refusals.fill(Refusal::None);
}

}  // namespace relia::drivers
