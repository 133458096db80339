// SPDX-License-Identifier: Apache-2.0
// reliad's parts put together: the output, the sources on their threads and
// the loop on its own, built from a configuration and rebuilt on reload
// without dropping the output.
#pragma once

#include "relia/daemon/config.hpp"
#include "relia/daemon/publisher.hpp"
#include "relia/daemon/source_thread.hpp"
#include "relia/daemon/tick_loop.hpp"

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace relia::daemon {

// What starting `config` needs of the environment it runs in, beyond the
// file (for `reliad --check`): the output's group and folder, the SolarXR
// socket folder ($XDG_RUNTIME_DIR, which the system service has not) and its
// path length. Every problem, one a line.
Status check_environment(const DaemonConfig& config);

class Service {
public:
    // Loads the model, opens the sources, creates the output and starts
    // ticking. Errors name the file or key at fault.
    static Result<std::unique_ptr<Service>> start(const DaemonConfig& config);
    Service(const DaemonConfig& config, Publisher publisher);  // idle until start() launches it
    ~Service();                                                // stops the loop and the sources, removes the output
    Service(const Service&) = delete;
    Service& operator=(const Service&) = delete;

    // Builds everything the new configuration needs first, and only then
    // swaps it in: on error the old configuration keeps running. The output
    // (its name, epoch and frame numbers) stays; output changes need a
    // restart. The OSC outputs are rebuilt: a reload adds or removes them.
    // Builds the new configuration's pipeline while the running one goes
    // on, calling `while_waiting` every 20 ms meanwhile (to feed a watchdog).
    Status reload(
        const DaemonConfig& config, const std::function<void()>& while_waiting = [] {});

    const LoopStats& stats() const { return stats_; }
    const Publisher& publisher() const { return publisher_; }
    Publisher& publisher() { return publisher_; }
    const DaemonConfig& config() const { return config_; }
    // The newest step's samples since the last call (one reader: the supervisor's calibration).
    bool take_step_samples(std::array<TrackerSample, kTrackerRoleCount>& out) { return step_samples_.take(out); }
    // For people and the systemd STATUS line: rate, output, each tracker, sources.
    std::string status_line() const;
    // Each output's state and counts into the segment (for `relia watch`); from the supervisor, not the loop.
    void publish_output_status();

private:
    struct Pipeline;

    Result<std::unique_ptr<Pipeline>> prepare(const DaemonConfig& config);
    // prepare() as out-parameters, for the thread that builds a reload's pipeline.
    void build(const DaemonConfig& config, std::unique_ptr<Pipeline>& pipeline, Status& outcome);
    // Starts the sources and the loop; the first tick waits at most `max_wait_ns` for a sample.
    void launch(Pipeline& pipeline, const RealtimeConfig& realtime, std::int64_t max_wait_ns);
    void halt();

    DaemonConfig config_;
    Publisher publisher_;
    TrackerInputs inputs_;
    StepSamples step_samples_;  // written by whichever loop runs, one at a time
    LoopStats stats_;
    std::unique_ptr<Pipeline> pipeline_;
};

}  // namespace relia::daemon
