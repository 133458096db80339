// SPDX-License-Identifier: Apache-2.0
#include "relia/outputs/osc_sender.hpp"

#include "osc_bundle.hpp"

namespace relia::outputs {
struct OscSender::Address {
    lo_address address = nullptr;
    ~Address()
    {
        if (address) lo_address_free(address);
    }
};

Result<std::unique_ptr<OscSender>> OscSender::open(const OscTarget& target, std::string_view table,
                                                   std::unique_ptr<OscEncoder> encoder)
{
    auto address = std::make_unique<Address>();
    const std::string port = std::to_string(target.port);
    address->address = lo_address_new(target.host.c_str(), port.c_str());
    if (!address->address)
        return Error{std::string(table) + ": cannot resolve " + target.host + ":" + port + " (check host and port)"};
    return std::unique_ptr<OscSender>(new OscSender(target, std::move(address), std::move(encoder)));
}

OscSender::OscSender(const OscTarget& target, std::unique_ptr<Address> address, std::unique_ptr<OscEncoder> encoder)
    : target_(target),
      address_(std::move(address)),
      encoder_(std::move(encoder)),
      thread_([this] { run(); })
{
}

OscSender::~OscSender()
{
    stop_.store(true);
    offered_.fetch_add(1, std::memory_order_release);
    offered_.notify_one();
    if (thread_.joinable()) thread_.join();
}

void OscSender::offer(const model::BodyFrame& frame)
{
    if (ticks_++ % static_cast<std::uint64_t>(target_.every) != 0) return;
    latest_.publish(frame);
    offered_.fetch_add(1, std::memory_order_release);
    offered_.notify_one();
}

void OscSender::run()
{
    std::uint64_t seen = 0;
    model::BodyFrame frame;
    while (true) {
        offered_.wait(seen, std::memory_order_acquire);
        if (stop_.load()) return;
        const std::uint64_t now = offered_.load(std::memory_order_acquire);
        if (now - seen > 1) skipped_.fetch_add(now - seen - 1, std::memory_order_relaxed);
        seen = now;
        if (!latest_.take(frame)) continue;
        const bool sent = frame.body.finite() && encoder_->send(frame, address_->address);
        (sent ? sent_ : failed_).fetch_add(1, std::memory_order_relaxed);
    }
}

OscCounts OscSender::counts() const
{
    return {sent_.load(std::memory_order_relaxed), skipped_.load(std::memory_order_relaxed),
            failed_.load(std::memory_order_relaxed)};
}

std::string OscSender::describe(std::string_view name) const
{
    const OscCounts c = counts();
    return std::string(name) + " to " + target_.host + ":" + std::to_string(target_.port) + ": " +
           std::to_string(c.sent) + " sent, " + std::to_string(c.skipped) + " skipped, " + std::to_string(c.failed) +
           " failed";
}

}  // namespace relia::outputs
