// SPDX-License-Identifier: Apache-2.0
// A stand-in for Monado's solarxr driver, for the SolarXR server's tests:
// the driver's socket lookup, the exact bytes it sends (docs/outputs.md,
// "SolarXR": the handshake and the steady state), its framing, and flatc-generated readers (with the
// Verifier) to decode what comes back.
#pragma once

#include "all_generated.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relia::testing::solarxr {

namespace fb = solarxr_protocol;
using fb::datatypes::BodyPart;

inline std::vector<std::uint8_t> hex(std::string_view text)
{
    std::vector<std::uint8_t> out;
    for (std::size_t i = 0; i + 1 < text.size(); ++i)
        if (std::isxdigit(static_cast<unsigned char>(text[i])) &&
            std::isxdigit(static_cast<unsigned char>(text[i + 1]))) {
            out.push_back(static_cast<std::uint8_t>(std::stoi(std::string(text.substr(i, 2)), nullptr, 16)));
            ++i;
        }
    return out;
}

// The driver's handshake (SettingsRequest + PollDataFeed, with trackers) and steady-state poll.
inline const std::vector<std::uint8_t> kHandshake =
    hex("a0 00 00 00 0c 00 00 00 08 00 0c 00 04 00 08 00 08 00 00 00 30 00 00 00 04 00 00 00 01 00 00 00 "
        "10 00 00 00 0a 00 09 00 00 00 08 00 04 00 00 00 0c 00 00 00 0c 00 00 00 06 00 00 00 04 00 04 00 "
        "04 00 00 00 01 00 00 00 0c 00 00 00 08 00 09 00 08 00 04 00 08 00 00 00 10 00 00 00 01 00 00 00 "
        "06 00 08 00 04 00 00 00 08 00 00 00 10 00 00 00 0c 00 09 00 00 00 00 00 04 00 08 00 0c 00 00 00 "
        "18 00 00 00 01 00 00 00 28 00 00 00 0c 00 00 00 06 00 08 00 04 00 00 00 08 00 00 00 01 00 00 00");
inline const std::vector<std::uint8_t> kPoll =
    hex("78 00 00 00 0c 00 00 00 06 00 08 00 04 00 00 00 08 00 00 00 04 00 00 00 01 00 00 00 0c 00 00 00 "
        "08 00 09 00 08 00 04 00 08 00 00 00 08 00 00 00 01 00 00 00 2c 00 00 00 10 00 00 00 0c 00 09 00 "
        "00 00 00 00 04 00 08 00 0c 00 00 00 24 00 00 00 01 00 00 00 4c 00 00 00 18 00 00 00 14 00 08 00 "
        "00 00 00 00 04 00 05 00 06 00 00 00 00 00 07 00 14 00 00 00 01 01 01 01");

// solarxr_ipc_socket_find's first candidate: $XDG_RUNTIME_DIR/<name>, if it is a socket.
inline std::optional<std::filesystem::path> find_socket(const char* name)
{
    const char* dir = std::getenv("XDG_RUNTIME_DIR");
    if (!dir) return std::nullopt;
    const std::filesystem::path path = std::filesystem::path(dir) / name;
    struct stat st {};
    if (stat(path.c_str(), &st) != 0 || !S_ISSOCK(st.st_mode)) return std::nullopt;
    return path;
}

class Runtime {
public:
    explicit Runtime(const char* socket_name = "SlimeVRRpc")
    {
        const auto path = find_socket(socket_name);
        EXPECT_TRUE(path) << "no " << socket_name << " socket";
        fd_ = socket(PF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        std::strncpy(address.sun_path, path->c_str(), sizeof address.sun_path - 1);
        connected_ = connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
    }
    ~Runtime() { close(fd_); }
    bool connected() const { return connected_; }
    int fd() const { return fd_; }

    void send_bytes(const std::vector<std::uint8_t>& bytes)
    {
        ASSERT_EQ(send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL), static_cast<ssize_t>(bytes.size()));
    }
    // One framed message (the length counts itself); nullopt on close or after 3 s.
    std::optional<std::vector<std::uint8_t>> receive()
    {
        std::uint8_t header[4];
        if (!read_exactly(header, 4)) return std::nullopt;
        const std::uint32_t length = header[0] | header[1] << 8 | header[2] << 16 | std::uint32_t(header[3]) << 24;
        if (length < 4 || length > 0x100004) return std::nullopt;
        std::vector<std::uint8_t> body(length - 4);
        if (!read_exactly(body.data(), body.size())) return std::nullopt;
        return body;
    }
    // True when the server closed the connection within 3 s.
    bool closed_by_server()
    {
        std::uint8_t byte;
        pollfd p{fd_, POLLIN, 0};
        while (poll(&p, 1, 3000) > 0) {
            const ssize_t n = recv(fd_, &byte, 1, 0);
            if (n <= 0) return true;
        }
        return false;
    }

private:
    bool read_exactly(std::uint8_t* out, std::size_t size)
    {
        for (std::size_t got = 0; got < size;) {
            pollfd p{fd_, POLLIN, 0};
            if (poll(&p, 1, 3000) <= 0) return false;
            const ssize_t n = recv(fd_, out + got, size - got, 0);
            if (n <= 0) return false;
            got += static_cast<std::size_t>(n);
        }
        return true;
    }
    int fd_ = -1;
    bool connected_ = false;
};

inline const fb::MessageBundle* verified(const std::vector<std::uint8_t>& body)
{
    flatbuffers::Verifier verifier(body.data(), body.size());
    EXPECT_TRUE(verifier.VerifyBuffer<fb::MessageBundle>(nullptr));
    return flatbuffers::GetRoot<fb::MessageBundle>(body.data());
}

// What the driver requires of an update: exactly one data-feed message, a DataFeedUpdate.
inline const fb::data_feed::DataFeedUpdate* update_of(const fb::MessageBundle* bundle)
{
    if (!bundle->data_feed_msgs() || bundle->data_feed_msgs()->size() != 1) return nullptr;
    return bundle->data_feed_msgs()->Get(0)->message_as_DataFeedUpdate();
}

inline const fb::data_feed::Bone* bone(const fb::data_feed::DataFeedUpdate* update, BodyPart part)
{
    for (const auto* b : *update->bones())
        if (b->body_part() == part) return b;
    return nullptr;
}

inline Eigen::Quaternionf quat(const fb::datatypes::math::Quat* q) { return {q->w(), q->x(), q->y(), q->z()}; }
inline Eigen::Vector3f vec(const fb::datatypes::math::Vec3f* v) { return {v->x(), v->y(), v->z()}; }

// The byte stream the newer driver's feeder writes to SlimeVRInput
// (feeder.c; docs/outputs.md, "SlimeVRInput"): SlimeVR bridge protobuf messages encoded
// by hand, varints as fixed 5-byte (non-minimal) encodings, each message in
// its own frame whose u32 length counts itself.
class FeederStream {
public:
    static constexpr int kHmd = 19, kLeftController = 13, kRightController = 14;

    std::vector<std::uint8_t> tracker_added(int id, int role, std::string_view serial, std::string_view name) const
    {
        std::vector<std::uint8_t> inner;
        varint_field(inner, 1, static_cast<std::uint32_t>(id));
        varint_field(inner, 4, static_cast<std::uint32_t>(role));
        string_field(inner, 2, serial);
        string_field(inner, 5, "Monado");
        string_field(inner, 3, name);
        return framed(3, inner);
    }
    // Without `position`, as the feeder sends a device whose position is not valid.
    std::vector<std::uint8_t> position(int id, const Eigen::Quaternionf& q,
                                       const std::optional<Eigen::Vector3f>& p) const
    {
        std::vector<std::uint8_t> inner;
        varint_field(inner, 1, static_cast<std::uint32_t>(id));
        if (p)
            for (int k = 0; k < 3; ++k) float_field(inner, 2 + k, (*p)[k]);
        float_field(inner, 5, q.x());
        float_field(inner, 6, q.y());
        float_field(inner, 7, q.z());
        float_field(inner, 8, q.w());
        varint_field(inner, 9, 3);  // FULL
        return framed(1, inner);
    }
    // The bridge's TrackerStatus: 0 DISCONNECTED, 1 OK, 2 BUSY, 3 ERROR, 4 OCCLUDED.
    static constexpr int kDisconnected = 0, kOk = 1, kOccluded = 4;
    std::vector<std::uint8_t> status(int id, int value) const
    {
        std::vector<std::uint8_t> inner;
        varint_field(inner, 1, static_cast<std::uint32_t>(id));
        varint_field(inner, 2, static_cast<std::uint32_t>(value));
        return framed(4, inner);
    }

private:
    static void varint5(std::vector<std::uint8_t>& out, std::uint32_t v)
    {
        for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::uint8_t>((v >> (7 * k)) & 0x7f) | 0x80);
        out.push_back(static_cast<std::uint8_t>(v >> 28));
    }
    static void varint_field(std::vector<std::uint8_t>& out, int field, std::uint32_t v)
    {
        out.push_back(static_cast<std::uint8_t>(field << 3));
        varint5(out, v);
    }
    static void float_field(std::vector<std::uint8_t>& out, int field, float v)
    {
        out.push_back(static_cast<std::uint8_t>(field << 3 | 5));
        std::uint32_t bits;
        std::memcpy(&bits, &v, 4);
        for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::uint8_t>(bits >> (8 * k)));
    }
    static void string_field(std::vector<std::uint8_t>& out, int field, std::string_view text)
    {
        out.push_back(static_cast<std::uint8_t>(field << 3 | 2));
        varint5(out, static_cast<std::uint32_t>(text.size()));
        out.insert(out.end(), text.begin(), text.end());
    }
    // ProtobufMessage { field: inner }, framed.
    static std::vector<std::uint8_t> framed(int field, const std::vector<std::uint8_t>& inner)
    {
        std::vector<std::uint8_t> message;
        message.push_back(static_cast<std::uint8_t>(field << 3 | 2));
        varint5(message, static_cast<std::uint32_t>(inner.size()));
        message.insert(message.end(), inner.begin(), inner.end());
        const std::uint32_t length = static_cast<std::uint32_t>(message.size() + 4);
        std::vector<std::uint8_t> out(length);
        for (int k = 0; k < 4; ++k) out[k] = static_cast<std::uint8_t>(length >> (8 * k));
        std::copy(message.begin(), message.end(), out.begin() + 4);
        return out;
    }
};

// Sends the driver's handshake: true when the answer is the one
// DataFeedUpdate the driver requires.
inline bool handshake(Runtime& runtime)
{
    if (!runtime.connected()) return false;
    runtime.send_bytes(kHandshake);
    const auto first = runtime.receive();
    return first && update_of(verified(*first)) != nullptr;
}

}  // namespace relia::testing::solarxr
