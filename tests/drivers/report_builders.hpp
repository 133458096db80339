// SPDX-License-Identifier: Apache-2.0
// Device messages built from the documented byte layouts
// (docs/hardware.md, "Byte layouts"), for feeding parsers and fakes.
#pragma once

#include "relia/drivers/hid/hydra.hpp"
#include "relia/drivers/hid/wintracker.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace relia::test {

inline void put_i16(std::vector<std::uint8_t>& bytes, std::size_t at, int value)
{
    const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(value));
    bytes[at] = static_cast<std::uint8_t>(u & 0xff);
    bytes[at + 1] = static_cast<std::uint8_t>(u >> 8);
}

struct RawController {
    int x_mm = 0, y_mm = 0, z_mm = 0;      // raw device axes
    float qw = 1, qx = 0, qy = 0, qz = 0;  // raw quaternion
    std::uint8_t buttons = 0;
    std::uint8_t trigger = 0;
};

inline std::vector<std::uint8_t> hydra_report(std::uint8_t sequence, const RawController& c0, const RawController& c1)
{
    std::vector<std::uint8_t> bytes(drivers::hydra::kReportSize, 0);
    bytes[7] = sequence;
    const RawController* controllers[2] = {&c0, &c1};
    for (int c = 0; c < 2; ++c) {
        const std::size_t at = c == 0 ? 8 : 30;
        const RawController& r = *controllers[c];
        put_i16(bytes, at, r.x_mm);
        put_i16(bytes, at + 2, r.y_mm);
        put_i16(bytes, at + 4, r.z_mm);
        const float q[4] = {r.qw, r.qx, r.qy, r.qz};
        for (int i = 0; i < 4; ++i)
            put_i16(bytes, at + 6 + 2 * i, static_cast<int>(std::lround(std::min(q[i] * 32768.0f, 32767.0f))));
        bytes[at + 14] = r.buttons;
        bytes[at + 19] = r.trigger;
    }
    return bytes;
}

// Position in 0.1 mm, quaternion x 10000, device axes.
inline std::vector<std::uint8_t> wintracker_report(int sensor, int x, int y, int z, float qw = 1, float qx = 0,
                                                   float qy = 0, float qz = 0)
{
    std::vector<std::uint8_t> bytes(drivers::wintracker::kReportSize, 0);
    bytes[0] = 'D';
    bytes[1] = static_cast<std::uint8_t>('0' + sensor);
    put_i16(bytes, 2, x);
    put_i16(bytes, 4, y);
    put_i16(bytes, 6, z);
    const float q[4] = {qw, qx, qy, qz};
    for (int i = 0; i < 4; ++i) put_i16(bytes, 14 + 2 * i, static_cast<int>(std::lround(q[i] * 10000.0f)));
    return bytes;
}

}  // namespace relia::test
