// SPDX-License-Identifier: Apache-2.0
// The systemd notify protocol (sd_notify(3)) spoken directly: datagrams of
// "KEY=VALUE" lines to the socket named by $NOTIFY_SOCKET.
#pragma once

#include <chrono>
#include <optional>
#include <string_view>
#include <sys/socket.h>
#include <sys/un.h>

namespace relia::daemon {

class Notifier {
public:
    // Inactive (send() does nothing) when $NOTIFY_SOCKET is unset.
    static Notifier from_environment();
    Notifier(Notifier&& other) noexcept;
    Notifier& operator=(Notifier&&) = delete;
    ~Notifier();

    // e.g. "READY=1\nSTATUS=...". Never blocks; false when it was not sent.
    bool send(std::string_view message) const;
    // $WATCHDOG_USEC when the watchdog is meant for this process.
    std::optional<std::chrono::microseconds> watchdog_interval() const { return watchdog_; }

private:
    Notifier() = default;

    int fd_ = -1;
    sockaddr_un address_{};
    socklen_t address_size_ = 0;
    std::optional<std::chrono::microseconds> watchdog_;
};

}  // namespace relia::daemon
