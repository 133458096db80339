// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/can/can_link.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>

namespace relia::drivers::can {

CanSocketLink::CanSocketLink(UniqueFd socket, std::string name) : socket_(std::move(socket)), name_(std::move(name)) {}

ReadResult CanSocketLink::read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout)
{
    pollfd pfd{socket_.get(), POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(timeout.count()));
    if (ready == 0 || (ready < 0 && errno == EINTR)) return {ReadStatus::Timeout, 0};
    if (ready < 0) return {ReadStatus::Failed, 0};
    const ssize_t n = ::recv(socket_.get(), buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (n > 0) return {ReadStatus::Data, static_cast<std::size_t>(n)};
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return {ReadStatus::Timeout, 0};
    // 0: the peer closed; ENETDOWN/ENODEV: the interface went down or away.
    return {ReadStatus::Disconnected, 0};
}

Status CanSocketLink::write(std::span<const std::uint8_t> bytes)
{
    if (::send(socket_.get(), bytes.data(), bytes.size(), MSG_DONTWAIT) != static_cast<ssize_t>(bytes.size()))
        return Error{name_ + ": sending a CAN frame failed: " + std::strerror(errno)};
    return Ok{};
}

Connection connect_socketcan(const std::string& interface)
{
    if (interface.empty() || interface.size() >= IFNAMSIZ)
        return {nullptr,
                {DeviceState::Error, "CAN interface name \"" + interface + "\" is not a valid interface name"}};
    UniqueFd socket(::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW));
    if (!socket) {
        const int error = errno;
        if (error == EAFNOSUPPORT || error == EPROTONOSUPPORT)
            return {nullptr,
                    {DeviceState::Error,
                     "this kernel has no SocketCAN (socket(AF_CAN): " + std::string(std::strerror(error)) +
                         "); load it with `sudo modprobe can-raw`"}};
        return {nullptr, {DeviceState::Error, "cannot create a CAN socket: " + std::string(std::strerror(error))}};
    }
    ifreq request{};
    std::strncpy(request.ifr_name, interface.c_str(), IFNAMSIZ - 1);
    if (::ioctl(socket.get(), SIOCGIFINDEX, &request) < 0)
        return {nullptr,
                {DeviceState::Lost, "no CAN interface \"" + interface +
                                        "\" (`ip link show type can` lists them; bring one up with `sudo ip "
                                        "link set " +
                                        interface + " up type can bitrate 1000000`)"}};
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = request.ifr_ifindex;
    if (::bind(socket.get(), reinterpret_cast<sockaddr*>(&address), sizeof address) < 0)
        return {nullptr,
                {DeviceState::Error, "cannot bind to CAN interface \"" + interface + "\": " + std::strerror(errno)}};
    return {std::make_unique<CanSocketLink>(std::move(socket), interface), {DeviceState::Lost, interface + " opened"}};
}

}  // namespace relia::drivers::can
