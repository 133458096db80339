// SPDX-License-Identifier: Apache-2.0
// [outputs.vrchat]: VRChat's OSC trackers: up to eight tracker slots, each a
// position and Euler angles in Unity's frame, and the head for VRChat's
// alignment.
#pragma once

#include "relia/core/result.hpp"
#include "relia/outputs/osc_sender.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <string_view>

namespace relia::outputs {

// The tracker slots, in slot order (slot = index + 1), as SlimeVR numbers
// them (third-party tools rely on it).
inline constexpr std::array<std::string_view, 8> kVrchatTrackerNames = {
    "hip", "left_foot", "right_foot", "left_knee", "right_knee", "chest", "left_elbow", "right_elbow"};

struct VrchatConfig {
    OscTarget target{"127.0.0.1", 9000, 1};  // VRChat's OSC input port
    // Bit i sends tracker slot i + 1; hip and feet by default, as VRChat
    // advises for trackers that are not drift-free.
    std::uint32_t trackers = 0b111;
    bool head_position = true;  // /tracking/trackers/head/position, for VRChat's alignment
    bool head_yaw = false;      // /tracking/trackers/head/rotation (yaw only)
};

class VrchatOutput final : public OscOutput {
public:
    // Resolves the address.
    static Result<std::unique_ptr<VrchatOutput>> open(const VrchatConfig& config);
    std::string_view name() const override { return "vrchat"; }

private:
    using OscOutput::OscOutput;
};

}  // namespace relia::outputs
