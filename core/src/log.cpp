// SPDX-License-Identifier: Apache-2.0
#include "relia/core/log.hpp"

#include <atomic>
#include <string>
#include <unistd.h>

namespace relia {
namespace {
std::atomic<LogLevel> g_level{LogLevel::Info};
}

void set_log_level(LogLevel level) { g_level.store(level, std::memory_order_relaxed); }

void log(LogLevel level, std::string_view message)
{
    if (static_cast<int>(level) > static_cast<int>(g_level.load(std::memory_order_relaxed))) return;
    std::string line = "<" + std::to_string(static_cast<int>(level)) + ">";
    line += message;
    line += '\n';
    // One write per line, so lines from different threads never interleave.
    const ssize_t ignored = ::write(STDERR_FILENO, line.data(), line.size());
    (void)ignored;
}

}  // namespace relia
