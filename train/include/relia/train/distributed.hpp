// SPDX-License-Identifier: Apache-2.0
// Data-parallel training on PyTorch's own distributed engine (c10d, as
// Debian's libtorch ships it): a TCPStore rendezvous, then Gloo collectives
// on the CPU. Every rank builds the same global batch from the iteration's
// seed and trains on its slice; the gradients are averaged across ranks
// after each backward pass, so N ranks train exactly what one process would
// with the whole batch.
#pragma once

#include "relia/core/result.hpp"

#include <torch/torch.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace relia::train {

struct DistributedOptions {
    int world_size = 1;
    int rank = 0;
    std::string master_host = "127.0.0.1";  // rank 0's address; it runs the store there
    int master_port = 29500;
    std::chrono::seconds timeout{60};  // for ranks to join, and for any collective
};

// HOST:PORT -> host and port; errors say what is wrong.
Status parse_master(const std::string& text, DistributedOptions& options);
// WORLD_SIZE, RANK, MASTER_ADDR, MASTER_PORT (torchrun's), where set.
Status options_from_environment(DistributedOptions& options);

class ProcessGroup {
public:
    // Joins the group: rank 0 starts the store and waits for the others (at
    // most `timeout`); errors name the rank, the master and the cause.
    static Result<std::unique_ptr<ProcessGroup>> join(const DistributedOptions& options);
    ~ProcessGroup();

    int rank() const { return options_.rank; }
    int world_size() const { return options_.world_size; }

    // Every rank's `text` must equal rank 0's (the config, the data): an
    // error names the first rank that differs.
    Status agree(const std::string& what, const std::string& text);
    // Rank 0's tensors into every rank's.
    Status broadcast(const std::vector<torch::Tensor>& tensors);
    // The mean over ranks of every tensor's gradient, in one flat all-reduce.
    Status average_gradients(const std::vector<torch::Tensor>& parameters);
    // The mean over ranks of `values` (losses, for the log).
    Status average(std::vector<double>& values);

private:
    struct Impl;
    ProcessGroup(DistributedOptions options, std::unique_ptr<Impl> impl);
    Status failed(const std::string& during, const std::exception& e) const;

    DistributedOptions options_;
    std::unique_ptr<Impl> impl_;
};

}  // namespace relia::train
