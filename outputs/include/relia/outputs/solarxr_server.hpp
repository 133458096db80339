// SPDX-License-Identifier: Apache-2.0
// A SolarXR server for Monado's and WiVRn's `solarxr` driver: with it every
// OpenXR app on those runtimes gets Relia's body (XR_FB_body_tracking,
// XR_META_body_tracking_full_body) and generic trackers.
//
// It listens on <runtime dir>/SlimeVRRpc, where the driver looks first
// (SlimeVR Server's name, so the two cannot run at once), answers the
// driver's handshake with one DataFeedUpdate and a SettingsResponse, answers
// every PollDataFeed and streams each new frame. It also listens on
// SlimeVRInput, where newer drivers write the headset and controller poses,
// and always reads it (an unread socket would block the runtime's writer),
// feeding them to a `solarxr` tracker source when one is configured.
// Everything runs on its own thread; a client that sends garbage or stops
// reading is dropped or skipped, never waited for. Each socket admits a few
// clients of its own, drops those that say nothing within a deadline (and
// the oldest such one when a newcomer finds it full), and reads each client
// a bounded amount per pass, so that no client can lock out or starve the runtime.
#pragma once

#include "relia/core/result.hpp"
#include "relia/drivers/runtime_devices.hpp"
#include "relia/outputs/frame_output.hpp"

#include <atomic>
#include <filesystem>
#include <memory>
#include <thread>

namespace relia::outputs {

// [outputs.solarxr]: listening where the driver looks.
struct SolarxrConfig {
    std::filesystem::path socket_dir;  // empty: $XDG_RUNTIME_DIR
};

// The folder the sockets go in (socket_dir, or $XDG_RUNTIME_DIR); an error
// when it is unknown or makes a socket path too long.
Result<std::filesystem::path> solarxr_socket_dir(const SolarxrConfig& config);

class SolarxrServer final : public FrameOutput {
public:
    // Binds both sockets (replacing stale ones; refusing when another server
    // answers on them) and starts serving. With `runtime`, what arrives on
    // SlimeVRInput (the headset and controllers) is decoded into it.
    static Result<std::unique_ptr<SolarxrServer>> open(const SolarxrConfig& config, float height,
                                                       std::shared_ptr<drivers::RuntimeDevices> runtime = nullptr);
    ~SolarxrServer() override;  // stops, closes, removes its socket files
    SolarxrServer(const SolarxrServer&) = delete;
    SolarxrServer& operator=(const SolarxrServer&) = delete;

    void offer(const model::BodyFrame& frame) override;  // a copy and an eventfd write
    std::string describe() const override;
    std::string_view name() const override { return "solarxr"; }
    bool connected() const override { return counts().clients > 0; }
    const std::filesystem::path& rpc_path() const;
    // The body's height for what it streams from now on (a reload that keeps the server).
    void set_height(float height);

    struct Counts {
        std::uint64_t updates = 0;  // DataFeedUpdates sent
        std::uint64_t skipped = 0;  // not sent: the client had not taken the previous one yet
        std::uint64_t dropped = 0;  // clients dropped for a bad message or a closed socket
        std::uint32_t clients = 0;  // runtimes connected now (that did the handshake)
    };
    Counts counts() const;

private:
    struct Impl;
    explicit SolarxrServer(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace relia::outputs
