// SPDX-License-Identifier: Apache-2.0
// A tracker source polled on its own thread, handing each sample to the loop
// through the latest-value slot of every role it feeds.
#pragma once

#include "relia/core/tracker_source.hpp"
#include "relia/daemon/config.hpp"
#include "relia/daemon/publisher.hpp"
#include "relia/daemon/tick_loop.hpp"
#include "relia/drivers/runtime_devices.hpp"

#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace relia::daemon {

class SourceThread {
public:
    // `status_out`, when given, gets every change of the source's status as
    // source number `index` of the shared output (relia watch shows them).
    // The source has placed its sensors into its frames' role slots; it feeds
    // the roles in `roles` (a tracker mask). Each sample is good for the loop
    // for `max_sample_age_ns` when above 0, otherwise for a window learned
    // from its own device's rate (SampleWindow). Poses the source itself
    // refused are counted in `stats` and the shared output, as the input
    // stage's refusals are.
    SourceThread(std::unique_ptr<TrackerSource> source, std::uint8_t roles, TrackerInputs& inputs,
                 std::string name = {}, Publisher* status_out = nullptr, std::uint32_t index = 0,
                 std::int64_t max_sample_age_ns = 0, LoopStats* stats = nullptr);
    ~SourceThread();  // stops and joins
    SourceThread(const SourceThread&) = delete;
    SourceThread& operator=(const SourceThread&) = delete;

    // Starts polling on a thread of its own, SCHED_FIFO `priority` when realtime is enabled.
    void start(const RealtimeConfig& realtime = {.enabled = false}, int priority = 1);
    DeviceStatus status() const;
    const std::string& name() const { return name_; }
    // CLOCK_MONOTONIC stamp of the first sample; 0 before it.
    std::int64_t first_sample_ns() const { return first_sample_ns_.load(std::memory_order_acquire); }

private:
    void run(std::stop_token stop);

    void report(const DeviceStatus& status);
    void count_refusal(int role, Refusal refusal);

    std::unique_ptr<TrackerSource> source_;
    std::uint8_t roles_;
    TrackerInputs& inputs_;
    std::string name_;
    Publisher* status_out_;
    std::uint32_t index_;
    LoopStats* stats_;
    std::array<SampleWindow, kTrackerRoleCount> windows_;  // one per role: each device keeps its own rate
    std::atomic<std::int64_t> first_sample_ns_{0};
    mutable std::mutex status_mutex_;
    DeviceStatus status_;
    std::jthread thread_;
};

// The roles that source `index` of `config` feeds, as a tracker mask.
std::uint8_t roles_fed_by(const DaemonConfig& config, int index);

// The source `config.sources[index]` describes, placing its sensors into the
// role slots of its frames once, for the roles bound to it: a device's sensor
// `device_sensor` (through its Placement), a replay's recorded tracker `sensor`.
// `runtime`: the SolarXR server's record of the runtime's devices, for a solarxr source.
Result<std::unique_ptr<TrackerSource>> make_source(const DaemonConfig& config, int index,
                                                   std::shared_ptr<drivers::RuntimeDevices> runtime = nullptr);

}  // namespace relia::daemon
