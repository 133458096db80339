// SPDX-License-Identifier: Apache-2.0
// Data-parallel training on c10d (Gloo over 127.0.0.1): two ranks train
// exactly what one process trains with the combined batch, and a rank that
// never joins is a clear error in bounded time, never a hang.
#include "relia/replay/recording.hpp"
#include "relia/train/trainer.hpp"
#include "sample_clips.hpp"

#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace relia;
using relia::testing::sample_clips;
namespace fs = std::filesystem;

namespace {

train::TrainOptions options(const fs::path& dir)
{
    train::TrainOptions o = relia::testing::tiny_options(dir, 5);
    o.learning_rate = train::TrainOptions{}.learning_rate;  // the default, 5e-4
    o.checkpoint_every = 100;
    o.seed = 5;
    return o;
}

int free_port()
{
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
    getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
    close(fd);
    return ntohs(address.sin_port);
}

fs::path temp(const std::string& name)
{
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-ddp-" + std::to_string(getpid()) + "-" + name);
    fs::remove_all(dir);
    return dir;
}

// The gradients an iteration applies, flattened, one vector per parameter.
using Gradients = std::vector<std::vector<float>>;

Gradients copy_gradients(const std::vector<torch::Tensor>& parameters)
{
    Gradients out;
    for (const torch::Tensor& p : parameters) {
        const torch::Tensor g =
            p.grad().defined() ? p.grad().detach().contiguous().reshape(-1) : torch::zeros({p.numel()});
        out.emplace_back(g.data_ptr<float>(), g.data_ptr<float>() + g.numel());
    }
    return out;
}

// FNV-1a over the gradients' bytes: equal exactly when every bit is.
std::uint64_t fingerprint(const Gradients& gradients)
{
    std::uint64_t hash = 1469598103934665603ull;
    for (const auto& g : gradients)
        for (const float value : g) {
            std::uint32_t bits = 0;
            std::memcpy(&bits, &value, sizeof bits);
            for (int b = 0; b < 4; ++b) hash = (hash ^ ((bits >> (8 * b)) & 0xffu)) * 1099511628211ull;
        }
    return hash;
}

// The two ranks' and the one process's gradients are sums of the same float
// terms in another order: the batch mean (one mean of 8 sequences, or the mean
// of two means of 4), and in the backward pass the products over the batch's
// 8 x 16 frames, which the BLAS blocks by shape and by CPU kernel. A float
// sum of n terms is off by at most about n * 2^-24 of its terms' magnitude
// (Higham, Accuracy and Stability, 4.2): 128 x 6e-8 = 7.6e-6 for one product,
// compounded over the network's dozen layers on a path (1e-4), with a factor
// 10 for cancellation. A rank that trains the wrong slice, or a mean not
// divided by the ranks, is off by order 1.
constexpr double kGradientTolerance = 1e-3;  // of each tensor's gradient norm

}  // namespace

TEST(DistributedTraining, TwoRanksTrainWhatOneProcessTrainsWithTheCombinedBatch)
{
    const auto clips = sample_clips();
    const fs::path single = temp("single"), ranks = temp("ranks"), rank1_file = temp("rank1-fingerprints");
    train::TrainOptions alone = options(single);
    alone.log_every = 1;  // TrainResult::first is then the first iteration's losses
    Gradients one_process;
    alone.on_gradients = [&](int it, const std::vector<torch::Tensor>& p) {
        if (it == 0) one_process = copy_gradients(p);
    };
    auto one = train::train(clips, alone);
    ASSERT_TRUE(one) << one.error().message;

    // Rank 1 in a process of its own, as ranks are (threads would share
    // libtorch's global generator while each builds its network); it writes
    // what it applied each iteration for rank 0's process to compare.
    const int port = free_port();
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        train::TrainOptions o = options(ranks);
        o.log_every = 1;
        o.distributed = train::DistributedOptions{2, 1, "127.0.0.1", port, std::chrono::seconds(30)};
        std::ofstream out(rank1_file);
        o.on_gradients = [&](int, const std::vector<torch::Tensor>& p) {
            out << fingerprint(copy_gradients(p)) << "\n";
        };
        const bool trained = static_cast<bool>(train::train(clips, o));
        out.close();
        _exit(trained && out ? 0 : 1);
    }
    train::TrainOptions o = options(ranks);
    o.log_every = 1;
    o.distributed = train::DistributedOptions{2, 0, "127.0.0.1", port, std::chrono::seconds(30)};
    Gradients first_iteration;
    std::vector<std::uint64_t> rank0;
    o.on_gradients = [&](int it, const std::vector<torch::Tensor>& p) {
        Gradients g = copy_gradients(p);
        rank0.push_back(fingerprint(g));
        if (it == 0) first_iteration = std::move(g);
    };
    auto two = train::train(clips, o);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(two) << two.error().message;
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "rank 1 failed";

    // Both ranks apply the very same averaged gradients every iteration, bit
    // for bit, so they stay one model.
    std::vector<std::uint64_t> rank1;
    std::ifstream in(rank1_file);
    for (std::uint64_t f = 0; in >> f;) rank1.push_back(f);
    EXPECT_EQ(rank0.size(), 5u);
    EXPECT_EQ(rank1, rank0);

    // On the same starting weights, the averaged gradients are the combined
    // batch's, tensor by tensor, up to float summation order.
    ASSERT_EQ(first_iteration.size(), one_process.size());
    double worst = 0.0;
    for (std::size_t t = 0; t < one_process.size(); ++t) {
        double difference = 0.0, norm = 0.0;
        for (std::size_t i = 0; i < one_process[t].size(); ++i) {
            difference += std::pow(double(first_iteration[t][i]) - one_process[t][i], 2);
            norm += std::pow(double(one_process[t][i]), 2);
        }
        ASSERT_GT(norm, 0.0) << "parameter " << t << " has no gradient";
        const double relative = std::sqrt(difference / norm);
        EXPECT_LT(relative, kGradientTolerance) << "parameter " << t;
        worst = std::max(worst, relative);
    }
    std::printf("largest relative gradient difference, 2 ranks against 1 process: %.3g\n", worst);
    // And the losses the ranks report (averaged) are the combined batch's.
    EXPECT_NEAR(two->first.total, one->first.total, kGradientTolerance * std::abs(one->first.total));
}

TEST(DistributedTraining, ARankThatNeverJoinsIsAClearErrorInBoundedTime)
{
    const auto clips = sample_clips();
    train::TrainOptions o = options(temp("alone"));
    o.distributed = train::DistributedOptions{2, 0, "127.0.0.1", free_port(), std::chrono::seconds(2)};
    const auto begin = std::chrono::steady_clock::now();
    auto result = train::train(clips, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    ASSERT_FALSE(result);
    EXPECT_NE(result.error().message.find("rank 0 of 2: cannot join the training group at 127.0.0.1:"),
              std::string::npos)
        << result.error().message;
    EXPECT_LT(seconds, 15.0);

    // An uneven split of the batch is refused up front.
    o.batch = 7;
    auto uneven = train::train(clips, o);
    ASSERT_FALSE(uneven);
    EXPECT_NE(uneven.error().message.find("--batch 7 must divide evenly over 2 ranks"), std::string::npos);
}

TEST(DistributedTraining, MasterAndEnvironmentAreChecked)
{
    train::DistributedOptions o;
    EXPECT_TRUE(train::parse_master("10.0.0.2:29501", o));
    EXPECT_EQ(o.master_host, "10.0.0.2");
    EXPECT_EQ(o.master_port, 29501);
    EXPECT_FALSE(train::parse_master("10.0.0.2", o));
    EXPECT_FALSE(train::parse_master(":29501", o));
    EXPECT_FALSE(train::parse_master("host:99999", o));
    setenv("WORLD_SIZE", "3", 1);
    setenv("RANK", "2", 1);
    setenv("MASTER_ADDR", "10.0.0.9", 1);
    setenv("MASTER_PORT", "29600", 1);
    ASSERT_TRUE(train::options_from_environment(o));
    EXPECT_EQ(o.world_size, 3);
    EXPECT_EQ(o.rank, 2);
    EXPECT_EQ(o.master_host, "10.0.0.9");
    EXPECT_EQ(o.master_port, 29600);
    setenv("RANK", "two", 1);
    EXPECT_FALSE(train::options_from_environment(o));
    for (const char* name : {"WORLD_SIZE", "RANK", "MASTER_ADDR", "MASTER_PORT"}) unsetenv(name);
}
