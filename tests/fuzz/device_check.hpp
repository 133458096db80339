// SPDX-License-Identifier: Apache-2.0
// What every device parser must guarantee whatever the bytes: a reading it
// calls valid has a finite pose and a unit quaternion.
#pragma once

#include "fuzz_check.hpp"
#include "relia/drivers/protocol.hpp"

#include <algorithm>

namespace relia::fuzz {

inline void check_frame(const drivers::SensorFrame& frame)
{
    for (const drivers::SensorReading& r : frame.sensors) {
        if (!r.valid) continue;
        check(r.present);
        check(r.pose.position.allFinite());
        check(r.pose.orientation.coeffs().allFinite());
        check(std::abs(r.pose.orientation.squaredNorm() - 1.0f) < 1e-3f);
    }
}

// Feeds `data` to `protocol` in pieces of `piece` bytes and drains its frames.
inline void feed_in_pieces(drivers::Protocol& protocol, const std::uint8_t* data, std::size_t size, std::size_t piece)
{
    drivers::SensorFrame frame;
    for (std::size_t at = 0; at < size; at += piece) {
        protocol.feed({data + at, std::min(piece, size - at)}, static_cast<std::int64_t>(at));
        while (protocol.next(frame)) check_frame(frame);
    }
}

}  // namespace relia::fuzz
