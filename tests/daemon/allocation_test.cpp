// SPDX-License-Identifier: Apache-2.0
// The animator's step(), the daemon's tick and a streaming driver must not allocate: this binary
// counts every malloc (operator new and Eigen both end there) while they run.
#include "random_weights.hpp"
#include "relia/daemon/tick_loop.hpp"
#include "relia/drivers/can/can_link.hpp"
#include "relia/drivers/can/can_tracker.hpp"
#include "relia/drivers/device_driver.hpp"
#include "relia/model/animator.hpp"
#include "relia/outputs/solarxr_server.hpp"
#include "relia/outputs/vmc_output.hpp"
#include "relia/outputs/vrchat_output.hpp"

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <gtest/gtest.h>
#include <limits>
#include <sys/socket.h>
#include <unistd.h>

extern "C" void* __libc_malloc(std::size_t size);

namespace {
// Per thread: the output threads beside the loop allocate as they please.
thread_local bool counting = false;
std::atomic<long> allocations{0};
}  // namespace

extern "C" void* malloc(std::size_t size)
{
    if (counting) allocations.fetch_add(1, std::memory_order_relaxed);
    return __libc_malloc(size);
}

using namespace relia;
using namespace relia::model;

TEST(Animator, StepAllocatesNothing)
{
    for (const KernelPath path : supported_kernel_paths()) {
        for (const WeightPrecision precision : {WeightPrecision::Float32, WeightPrecision::Float16}) {
            for (const char* name : {"tiny", "default", "default-pelvis"}) {
                const KernelChoice kernels{path, precision};
                SCOPED_TRACE(std::string(name) + " on " + kernels.describe());
                const NetworkConfig& config = *find_config(name);
                Animator animator(relia::testing::random_weights(config, 2), kernels);
                TrackerInput in;
                for (int r = 0; r < 3; ++r)
                    in.poses[r].position = Eigen::Vector3f(0.1f * r, 1.2f + 0.2f * (r == 0), 0.0f);
                for (int f = 0; f < 200; ++f) {
                    in.valid_mask = f % 50 < 40 ? 0b111 : (f % 3 ? 0b001 : 0);
                    in.poses[1].position.x() += 0.001f;
                    allocations = 0;
                    counting = true;
                    const BodyPose& pose = animator.step(in);
                    counting = false;
                    ASSERT_EQ(allocations.load(), 0) << name << ", frame " << f;
                    ASSERT_TRUE(pose.positions[20].allFinite());
                }
                // The counter works: an allocation while counting is seen.
                counting = true;
                void* p = std::malloc(64);
                counting = false;
                std::free(p);
                EXPECT_EQ(allocations.load(), 1);
            }
        }
    }
}

// The daemon's tick: inputs taken, checked, animated, published and offered
// to both OSC outputs and the SolarXR server (whose threads encode and send
// meanwhile); and an output tick between two steps, predicted.
TEST(TickLoop, TickAllocatesNothing)
{
    relia::daemon::DaemonConfig config = relia::daemon::default_config();
    config.output.name = "relia-alloc-test-" + std::to_string(getpid());
    relia::Result<relia::daemon::Publisher> publisher =
        relia::daemon::Publisher::create(config.output, config.frame_rate, config.configured_mask());
    ASSERT_TRUE(publisher.ok()) << publisher.error().message;
    relia::daemon::TrackerInputs inputs;
    relia::daemon::LoopStats stats;
    relia::outputs::VmcConfig vmc_config;
    vmc_config.target.port = 9;  // discard: nobody listens, the sends may fail
    relia::outputs::VrchatConfig vrchat_config;
    vrchat_config.target.port = 9;
    auto vmc = relia::outputs::VmcOutput::open(vmc_config, 1.7f);
    ASSERT_TRUE(vmc.ok()) << vmc.error().message;
    auto vrchat = relia::outputs::VrchatOutput::open(vrchat_config);
    ASSERT_TRUE(vrchat.ok()) << vrchat.error().message;
    const std::filesystem::path sockets =
        std::filesystem::temp_directory_path() / ("relia-alloc-" + std::to_string(getpid()));
    std::filesystem::create_directories(sockets);
    auto solarxr = relia::outputs::SolarxrServer::open({sockets}, 1.7f);
    ASSERT_TRUE(solarxr.ok()) << solarxr.error().message;
    relia::daemon::TickLoop loop(Animator(relia::testing::random_weights(*find_config("default"), 3)), config,
                                 *publisher, inputs, stats, {vmc->get(), vrchat->get(), solarxr->get()});
    for (int f = 0; f < 200; ++f) {
        for (int r = 0; r < 3; ++r) {
            RigidPose pose;
            pose.position = Eigen::Vector3f(0.1f * r + 0.001f * f, 1.2f + 0.2f * (r == 0), 0.0f);
            if (f % 7 == 0) pose.position.x() = std::numeric_limits<float>::quiet_NaN();  // rejected
            if (f % 50 < 40) inputs[r].publish({{pose, kTrackerValid}, f});
        }
        allocations = 0;
        counting = true;
        loop.tick(1000 * f);
        loop.publish(1000 * f + 500);  // a headset-rate frame between steps: predicted
        counting = false;
        ASSERT_EQ(allocations.load(), 0) << "tick " << f;
    }
    EXPECT_EQ(publisher->frames_published(), 400u);
    EXPECT_GT(stats.refused_total(0), 0u);
    const auto counts = (*vmc)->counts();
    EXPECT_GT(counts.sent + counts.failed, 0u);  // the output thread did its work beside the loop
    solarxr->reset();
    std::filesystem::remove_all(sockets);
}

// A hardware driver while streaming: read, parse, place. CAN frames over a
// socketpair through the real socket link and the CAN tracker protocol.
TEST(DeviceDriver, StreamingAllocatesNothing)
{
    namespace drv = relia::drivers;
    int fds[2];
    ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
    UniqueFd bus(fds[0]);
    auto end = std::make_shared<UniqueFd>(fds[1]);
    drv::Placement placement;
    placement.sensor_of_role = {0, 1, 2, -1};
    drv::DeviceDriver driver(
        "can", std::make_unique<drv::can_tracker::CanTrackerProtocol>(0x300, 2),
        [end] {
            return drv::Connection{std::make_unique<drv::can::CanSocketLink>(std::move(*end), "pair"), {}};
        },
        placement);
    TrackerFrame frame;
    for (int sample = 0; sample < 100; ++sample) {
        for (int tracker = 0; tracker < 3; ++tracker) {
            drv::can_tracker::Sample s;
            s.tracker = tracker;
            s.sequence = static_cast<std::uint8_t>(sample);
            s.pose.position = Eigen::Vector3f(0.1f * tracker, 1.5f, 0.001f * sample);
            for (const can_frame& f : drv::can_tracker::encode(s)) ASSERT_EQ(send(bus.get(), &f, sizeof f, 0), 16);
        }
        // The first poll connects (allocating); the streaming ones must not.
        allocations = 0;
        counting = sample > 0;
        const PollResult result = driver.poll(frame, std::chrono::milliseconds(500));
        counting = false;
        ASSERT_EQ(result, PollResult::Frame) << driver.status().message;
        ASSERT_EQ(frame.validity_mask(), 0b111) << "sample " << sample;
        ASSERT_EQ(allocations.load(), 0) << "sample " << sample;
    }
}
