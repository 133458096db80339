// SPDX-License-Identifier: Apache-2.0
// What the loop hands each published body to besides the shared memory: an
// output with a thread of its own (VMC, VRChat OSC, SolarXR). offer() runs on
// the loop thread and must neither allocate nor block.
#pragma once

#include "relia/model/body_stream.hpp"

#include <string>
#include <string_view>

namespace relia::outputs {

class FrameOutput {
public:
    virtual ~FrameOutput() = default;
    virtual void offer(const model::BodyFrame& frame) = 0;
    // For the log and the STATUS line: where it sends, and its counts.
    virtual std::string describe() const = 0;
    virtual std::string_view name() const = 0;  // its table's name: "vmc", "vrchat", "solarxr"
    // Has somewhere to send: always for UDP; a connected runtime for SolarXR.
    virtual bool connected() const = 0;
};

}  // namespace relia::outputs
