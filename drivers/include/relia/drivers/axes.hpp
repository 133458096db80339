// SPDX-License-Identifier: Apache-2.0
// Device axis conventions, converted into the project frame (right-handed,
// +y up, +z the direction the body faces, metres).
#pragma once

#include "relia/core/skeleton.hpp"

#include <cstdint>

namespace relia::drivers {

// Magnetic trackers of the Polhemus family (Liberty Latus, WintrackerIII):
// x forward, y right, z down. Project: x = -y, y = -z, z = x.
RigidPose from_polhemus_axes(const Eigen::Vector3f& position, const Eigen::Quaternionf& orientation);

// Little-endian fields of a device message.
inline std::int16_t read_i16(const std::uint8_t* bytes)
{
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(bytes[0] | (bytes[1] << 8)));
}
inline std::uint32_t read_u32(const std::uint8_t* bytes)
{
    return static_cast<std::uint32_t>(bytes[0]) | (static_cast<std::uint32_t>(bytes[1]) << 8) |
           (static_cast<std::uint32_t>(bytes[2]) << 16) | (static_cast<std::uint32_t>(bytes[3]) << 24);
}

}  // namespace relia::drivers
