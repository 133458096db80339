// SPDX-License-Identifier: Apache-2.0
// What the OSC outputs (VMC, VRChat) share: a UDP destination, and a thread
// of its own that sends the newest offered body, fed through a latest-value
// slot, so that the loop never allocates or blocks on an output; a slow
// output skips frames, it never delays one. Each protocol supplies only the
// encoding (OscEncoder, outputs/src/osc_bundle.hpp).
#pragma once

#include "relia/core/latest_value.hpp"
#include "relia/core/result.hpp"
#include "relia/model/body_stream.hpp"
#include "relia/outputs/frame_output.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <thread>

namespace relia::outputs {

struct OscTarget {
    std::string host = "127.0.0.1";
    int port = 0;
    int every = 1;  // send every Nth frame
};

struct OscCounts {
    std::uint64_t sent = 0;     // frames sent
    std::uint64_t skipped = 0;  // frames a newer one replaced before they went out
    std::uint64_t failed = 0;   // frames the network refused (or not finite: never sent)
};

class OscEncoder;

class OscSender {
public:
    // Resolves the destination (`table` names the configuration table in
    // messages, e.g. "outputs.vmc") and starts the sending thread.
    static Result<std::unique_ptr<OscSender>> open(const OscTarget& target, std::string_view table,
                                                   std::unique_ptr<OscEncoder> encoder);
    ~OscSender();  // stops and joins the sending thread, then frees the encoder
    OscSender(const OscSender&) = delete;
    OscSender& operator=(const OscSender&) = delete;

    // The loop's side, every tick: no allocation, no blocking (a copy into
    // the slot and a futex wake when the frame is one to send).
    void offer(const model::BodyFrame& frame);
    OscCounts counts() const;
    // e.g. "vmc to 127.0.0.1:39539: 1200 sent, 0 skipped, 0 failed".
    std::string describe(std::string_view name) const;

private:
    struct Address;
    OscSender(const OscTarget& target, std::unique_ptr<Address> address, std::unique_ptr<OscEncoder> encoder);
    void run();

    OscTarget target_;
    std::unique_ptr<Address> address_;
    std::unique_ptr<OscEncoder> encoder_;
    LatestValue<model::BodyFrame> latest_;
    std::uint64_t ticks_ = 0;  // the loop's, for the `every` divider
    std::atomic<std::uint64_t> offered_{0};
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> sent_{0}, skipped_{0}, failed_{0};
    std::thread thread_;  // last: it starts once everything above exists
};

// An output that sends over UDP through an OscSender (VMC, VRChat): UDP has
// nothing to connect to, so it is always connected.
class OscOutput : public FrameOutput {
public:
    void offer(const model::BodyFrame& frame) final { sender_->offer(frame); }
    std::string describe() const final { return sender_->describe(name()); }
    bool connected() const final { return true; }
    OscCounts counts() const { return sender_->counts(); }

protected:
    explicit OscOutput(std::unique_ptr<OscSender> sender) : sender_(std::move(sender)) {}

private:
    std::unique_ptr<OscSender> sender_;
};

}  // namespace relia::outputs
