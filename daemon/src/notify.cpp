// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/notify.hpp"

#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <utility>

namespace relia::daemon {

Notifier Notifier::from_environment()
{
    Notifier notifier;
    if (const char* usec = std::getenv("WATCHDOG_USEC")) {
        const char* pid = std::getenv("WATCHDOG_PID");
        const long long value = std::atoll(usec);
        if (value > 0 && (!pid || std::atoll(pid) == getpid())) notifier.watchdog_ = std::chrono::microseconds(value);
    }
    const char* path = std::getenv("NOTIFY_SOCKET");
    if (!path || (path[0] != '/' && path[0] != '@')) return notifier;
    const std::size_t length = std::strlen(path);
    if (length >= sizeof notifier.address_.sun_path) return notifier;
    notifier.address_.sun_family = AF_UNIX;
    std::memcpy(notifier.address_.sun_path, path, length);
    if (path[0] == '@') notifier.address_.sun_path[0] = '\0';  // abstract namespace
    notifier.address_size_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + length);
    notifier.fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    return notifier;
}

Notifier::Notifier(Notifier&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      address_(other.address_),
      address_size_(other.address_size_),
      watchdog_(other.watchdog_)
{
}

Notifier::~Notifier()
{
    if (fd_ >= 0) close(fd_);
}

bool Notifier::send(std::string_view message) const
{
    if (fd_ < 0) return false;
    return sendto(fd_, message.data(), message.size(), MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&address_),
                  address_size_) == static_cast<ssize_t>(message.size());
}

}  // namespace relia::daemon
