// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/realtime.hpp"

#include "relia/core/log.hpp"

#include <cstring>
#include <pthread.h>
#include <sched.h>
#include <string>

namespace relia::daemon {

void make_thread_realtime(const RealtimeConfig& realtime, int priority, std::string_view thread_name)
{
    if (!realtime.enabled) return;
    sched_param param{};
    param.sched_priority = priority;
    const std::string what = std::string(thread_name) + " thread";
    if (const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param))
        log_warning("realtime: cannot run the " + what + " with SCHED_FIFO priority " + std::to_string(priority) +
                    " (" + std::strerror(error) +
                    "); running with normal scheduling. Allow it with LimitRTPRIO= (the service file does) or set "
                    "[realtime] enabled = false");
    else
        log_debug("realtime: the " + what + " runs SCHED_FIFO priority " + std::to_string(priority));
}

}  // namespace relia::daemon
