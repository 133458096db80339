// SPDX-License-Identifier: Apache-2.0
#include "relia/core/tracker_source.hpp"

namespace relia {

std::string_view device_state_name(DeviceState state)
{
    switch (state) {
        case DeviceState::Connected: return "connected";
        case DeviceState::Lost: return "lost";
        case DeviceState::Error: return "error";
        case DeviceState::Finished: return "finished";
    }
    return "unknown";
}

}  // namespace relia
