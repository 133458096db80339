// SPDX-License-Identifier: Apache-2.0
// Logging to stderr with the "<N>" priority prefixes journald understands
// (sd-daemon(3)), one write() per line. Not for the real-time loop: it
// formats strings; the loop counts events and the supervisor logs them.
#pragma once

#include <cstdint>
#include <string_view>

namespace relia {

enum class LogLevel : std::uint8_t { Error = 3, Warning = 4, Info = 6, Debug = 7 };  // syslog priorities

void set_log_level(LogLevel level);
void log(LogLevel level, std::string_view message);

inline void log_error(std::string_view message) { log(LogLevel::Error, message); }
inline void log_warning(std::string_view message) { log(LogLevel::Warning, message); }
inline void log_info(std::string_view message) { log(LogLevel::Info, message); }
inline void log_debug(std::string_view message) { log(LogLevel::Debug, message); }

}  // namespace relia
