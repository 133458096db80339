// The OSC outputs (VMC, VRChat trackers): each on its own thread, fed by the
// loop through a latest-value slot, so the loop never allocates or blocks on
// an output; a slow output skips frames, it never delays one.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"
#include "relia/daemon/config.hpp"
#include "relia/daemon/frame_output.hpp"
#include "relia/daemon/latest_value.hpp"
#include "relia/relia_client.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

namespace relia::daemon {

class OscOutput final : public FrameOutput {
public:
    // Resolves the address; `height` scales the bone offsets VMC sends.
    static Result<std::unique_ptr<OscOutput>> open(const OscOutputConfig& config, float height);
    ~OscOutput() override;  // stops and joins the sending thread
    OscOutput(const OscOutput&) = delete;
    OscOutput& operator=(const OscOutput&) = delete;

    // The loop's side, every tick: no allocation, no blocking (a copy into
    // the slot and a futex wake when the frame is one to send).
    void offer(const relia_frame& frame) override;

    struct Counts {
        std::uint64_t sent = 0;     // frames sent
        std::uint64_t skipped = 0;  // frames a newer one replaced before they went out
        std::uint64_t failed = 0;   // frames the network refused (or not finite: never sent)
    };
    Counts counts() const;
    // For the log and the STATUS line, e.g. "vmc to 127.0.0.1:39539: 1200 sent, 0 skipped, 0 failed".
    std::string describe() const override;
    std::string_view name() const override;
    bool connected() const override { return true; }  // UDP: nothing to connect to

private:
    struct Impl;
    explicit OscOutput(std::unique_ptr<Impl> impl);
    void run();

    std::unique_ptr<Impl> impl_;
    LatestValue<relia_frame> latest_;
    std::uint64_t ticks_ = 0;  // the loop's, for the `every` divider
    std::atomic<std::uint64_t> offered_{0};
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> sent_{0}, skipped_{0}, failed_{0};
    std::thread thread_;
};

}  // namespace relia::daemon
