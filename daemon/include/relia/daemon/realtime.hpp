// SPDX-License-Identifier: Apache-2.0
// Real-time scheduling for the loop thread and the driver threads feeding it.
#pragma once

#include "relia/daemon/config.hpp"

#include <string_view>

namespace relia::daemon {

// SCHED_FIFO at `priority` for the calling thread when `realtime.enabled`;
// a warning that says how to allow it when the system refuses.
void make_thread_realtime(const RealtimeConfig& realtime, int priority, std::string_view thread_name);

}  // namespace relia::daemon
