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
#include <filesystem>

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

}  // namespace

TEST(DistributedTraining, TwoRanksTrainWhatOneProcessTrainsWithTheCombinedBatch)
{
    const auto clips = sample_clips();
    const fs::path single = temp("single"), ranks = temp("ranks");
    auto one = train::train(clips, options(single));
    ASSERT_TRUE(one) << one.error().message;

    // Rank 1 in a process of its own, as ranks are (threads would share
    // libtorch's global generator while each builds its network).
    const int port = free_port();
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        train::TrainOptions o = options(ranks);
        o.distributed = train::DistributedOptions{2, 1, "127.0.0.1", port, std::chrono::seconds(30)};
        _exit(train::train(clips, o) ? 0 : 1);
    }
    train::TrainOptions o = options(ranks);
    o.distributed = train::DistributedOptions{2, 0, "127.0.0.1", port, std::chrono::seconds(30)};
    auto two = train::train(clips, o);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(two) << two.error().message;
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "rank 1 failed";

    // The same losses (averaged over the ranks) and the same weights, up to
    // float rounding: the mean of two half-batch means is not summed in the
    // same order as one mean, and Adam's step (g / sqrt(v)) magnifies that
    // rounding for gradient components near zero, in proportion to the
    // learning rate (1.6e-5 after one step at 3e-3).
    EXPECT_NEAR(two->last.total, one->last.total, 1e-5);
    auto a = train::load_run(single), b = train::load_run(ranks);
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->tensors.size(), b->tensors.size());
    double worst = 0.0;
    for (std::size_t t = 0; t < a->tensors.size(); ++t)
        for (std::size_t i = 0; i < a->tensors[t].values.size(); ++i)
            worst = std::max(worst, static_cast<double>(std::abs(a->tensors[t].values[i] - b->tensors[t].values[i])));
    EXPECT_LT(worst, 1e-5);
    std::printf("largest weight difference, 2 ranks against 1 process: %.3g\n", worst);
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
