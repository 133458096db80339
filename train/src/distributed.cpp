// SPDX-License-Identifier: Apache-2.0
#include "relia/train/distributed.hpp"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <charconv>
#include <cstdlib>

namespace relia::train {

struct ProcessGroup::Impl {
    c10::intrusive_ptr<c10d::TCPStore> store;
    c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

Status parse_master(const std::string& text, DistributedOptions& options)
{
    const auto colon = text.rfind(':');
    int port = 0;
    const auto [end, ec] = colon == std::string::npos
                               ? std::from_chars(text.data(), text.data(), port)
                               : std::from_chars(text.data() + colon + 1, text.data() + text.size(), port);
    if (colon == std::string::npos || colon == 0 || ec != std::errc() || end != text.data() + text.size() || port < 1 ||
        port > 65535)
        return Error{"--master must be HOST:PORT, e.g. 192.168.1.10:29500 (got \"" + text + "\")"};
    options.master_host = text.substr(0, colon);
    options.master_port = port;
    return Ok{};
}

Status options_from_environment(DistributedOptions& options)
{
    const auto number = [](const char* name, int& out, int low, int high) -> Status {
        const char* value = std::getenv(name);
        if (!value) return Ok{};
        int parsed = 0;
        const std::string_view text(value);
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), parsed);
        if (ec != std::errc() || end != text.data() + text.size() || parsed < low || parsed > high)
            return Error{std::string(name) + "=" + value + ": must be a whole number from " + std::to_string(low) +
                         " to " + std::to_string(high)};
        out = parsed;
        return Ok{};
    };
    if (Status s = number("WORLD_SIZE", options.world_size, 1, 1024); !s) return s;
    if (Status s = number("RANK", options.rank, 0, 1023); !s) return s;
    if (Status s = number("MASTER_PORT", options.master_port, 1, 65535); !s) return s;
    if (const char* host = std::getenv("MASTER_ADDR")) options.master_host = host;
    return Ok{};
}

Result<std::unique_ptr<ProcessGroup>> ProcessGroup::join(const DistributedOptions& o)
{
    const std::string who = "rank " + std::to_string(o.rank) + " of " + std::to_string(o.world_size);
    const std::string master = o.master_host + ":" + std::to_string(o.master_port);
    if (o.rank < 0 || o.rank >= o.world_size)
        return Error{who + ": the rank must be from 0 to " + std::to_string(o.world_size - 1)};
    auto impl = std::make_unique<Impl>();
    try {
        c10d::TCPStoreOptions store;
        store.port = static_cast<std::uint16_t>(o.master_port);
        store.isServer = o.rank == 0;
        store.numWorkers = o.world_size;
        store.waitWorkers = true;
        store.timeout = o.timeout;
        impl->store = c10::make_intrusive<c10d::TCPStore>(o.master_host, store);
        auto gloo = c10d::ProcessGroupGloo::Options::create();
        gloo->timeout = o.timeout;
        // On one machine (a loopback master) the ranks talk over loopback; across
        // machines each uses the interface of its own host name.
        const bool local = o.master_host == "localhost" || o.master_host.starts_with("127.");
        gloo->devices.push_back(local ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                                      : c10d::ProcessGroupGloo::createDefaultDevice());
        impl->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl->store, o.rank, o.world_size, gloo);
    } catch (const std::exception& e) {
        std::string why = e.what();
        why = why.substr(0, why.find('\n'));
        return Error{who + ": cannot join the training group at " + master + " within " +
                     std::to_string(o.timeout.count()) + " s (" + why +
                     "): check --master, that every rank is started, and that the port is free"};
    }
    return std::unique_ptr<ProcessGroup>(new ProcessGroup(o, std::move(impl)));
}

ProcessGroup::ProcessGroup(DistributedOptions options, std::unique_ptr<Impl> impl)
    : options_(std::move(options)),
      impl_(std::move(impl))
{
}

ProcessGroup::~ProcessGroup() = default;

Status ProcessGroup::failed(const std::string& during, const std::exception& e) const
{
    std::string why = e.what();
    why = why.substr(0, why.find('\n'));
    return Error{"rank " + std::to_string(options_.rank) + " of " + std::to_string(options_.world_size) + ": " +
                 during + " failed (" + why + "): another rank stopped or cannot be reached"};
}

Status ProcessGroup::agree(const std::string& what, const std::string& text)
{
    try {
        const std::string key = what + "/" + std::to_string(options_.rank);
        impl_->store->set(key, std::vector<std::uint8_t>(text.begin(), text.end()));
        const std::vector<std::uint8_t> first = impl_->store->get(what + "/0");
        if (std::string(first.begin(), first.end()) != text)
            return Error{"rank " + std::to_string(options_.rank) + ": its " + what +
                         " differs from rank 0's; every rank must train the same " + what};
        // Everyone compared before anyone goes on (and rank 0 learns of a mismatch by the barrier failing).
        impl_->group->barrier()->wait();
    } catch (const std::exception& e) {
        return failed("comparing the " + what, e);
    }
    return Ok{};
}

Status ProcessGroup::broadcast(const std::vector<torch::Tensor>& tensors)
{
    try {
        torch::NoGradGuard no_grad;
        for (const torch::Tensor& t : tensors) {
            std::vector<at::Tensor> one{t.data()};
            impl_->group->broadcast(one)->wait();
        }
    } catch (const std::exception& e) {
        return failed("broadcasting rank 0's parameters", e);
    }
    return Ok{};
}

Status ProcessGroup::average_gradients(const std::vector<torch::Tensor>& parameters)
{
    try {
        torch::NoGradGuard no_grad;
        std::vector<torch::Tensor> grads;
        for (const torch::Tensor& p : parameters)
            grads.push_back(p.grad().defined() ? p.grad().reshape(-1) : torch::zeros({p.numel()}));
        std::vector<at::Tensor> flat{torch::cat(grads)};
        impl_->group->allreduce(flat)->wait();
        flat[0].div_(options_.world_size);
        std::int64_t at = 0;
        for (const torch::Tensor& p : parameters) {
            if (p.grad().defined()) p.mutable_grad().copy_(flat[0].narrow(0, at, p.numel()).view_as(p));
            at += p.numel();
        }
    } catch (const std::exception& e) {
        return failed("averaging the gradients", e);
    }
    return Ok{};
}

Status ProcessGroup::average(std::vector<double>& values)
{
    try {
        std::vector<at::Tensor> t{torch::tensor(values, torch::kFloat64)};
        impl_->group->allreduce(t)->wait();
        for (std::size_t i = 0; i < values.size(); ++i)
            values[i] = t[0][static_cast<std::int64_t>(i)].item<double>() / options_.world_size;
    } catch (const std::exception& e) {
        return failed("averaging the losses", e);
    }
    return Ok{};
}

}  // namespace relia::train
