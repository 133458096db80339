// SPDX-License-Identifier: Apache-2.0
// For devices that send one message per sensor (WintrackerIII, Latus, CAN
// trackers): collects the readings of one round over the sensors into a frame.
// A round ends at the highest sensor wanted, or when a sensor number repeats
// or goes back (a sensor of the round went missing).
#pragma once

#include "relia/drivers/protocol.hpp"

namespace relia::drivers {

class SensorCycle {
public:
    explicit SensorCycle(int highest_sensor) : highest_(highest_sensor) {}

    // Sensors above the highest wanted are ignored.
    void add(int sensor, const SensorReading& reading, std::int64_t timestamp_ns);
    bool next(SensorFrame& frame);
    void reset();

private:
    void finish_round();

    int highest_;
    int previous_ = -1;
    SensorFrame round_{};
    SensorFrame ready_{};
    bool has_ready_ = false;
};

}  // namespace relia::drivers
