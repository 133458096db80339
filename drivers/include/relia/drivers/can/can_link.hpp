// SPDX-License-Identifier: Apache-2.0
// CAN frames over a socket: a SocketCAN raw socket bound to an interface in
// use, or any socket that keeps 16-byte struct can_frame boundaries (tests use
// socketpair(AF_UNIX, SOCK_SEQPACKET)).
#pragma once

#include "relia/core/unique_fd.hpp"
#include "relia/drivers/link.hpp"

#include <string>

namespace relia::drivers::can {

class CanSocketLink final : public Link {
public:
    CanSocketLink(UniqueFd socket, std::string name);

    ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
    Status write(std::span<const std::uint8_t> bytes) override;
    std::string describe() const override { return name_; }

private:
    UniqueFd socket_;
    std::string name_;
};

// A raw SocketCAN socket on `interface` ("can0"). No such interface (yet):
// Lost, since USB CAN adapters come and go; no SocketCAN in the kernel: Error.
Connection connect_socketcan(const std::string& interface);

}  // namespace relia::drivers::can
