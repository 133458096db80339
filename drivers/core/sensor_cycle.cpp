// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/sensor_cycle.hpp"

namespace relia::drivers {

void SensorCycle::add(int sensor, const SensorReading& reading, std::int64_t timestamp_ns)
{
    if (sensor < 0 || sensor > highest_ || sensor >= kMaxSensors) return;
    if (previous_ >= 0 && sensor <= previous_) finish_round();  // the round lost its last sensors
    round_.timestamp_ns = timestamp_ns;
    round_.sensors[sensor] = reading;
    previous_ = sensor;
    if (sensor == highest_) finish_round();
}

bool SensorCycle::next(SensorFrame& frame)
{
    if (!has_ready_) return false;
    frame = ready_;
    has_ready_ = false;
    return true;
}

void SensorCycle::reset()
{
    previous_ = -1;
    round_.clear(0);
    has_ready_ = false;
}

void SensorCycle::finish_round()
{
    ready_ = round_;
    has_ready_ = true;
    round_.clear(0);
    previous_ = -1;
}

}  // namespace relia::drivers
