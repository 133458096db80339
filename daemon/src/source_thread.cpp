// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/source_thread.hpp"

#include "relia/core/log.hpp"
#include "relia/daemon/realtime.hpp"
#include "relia/replay/replay_source.hpp"

namespace relia::daemon {

using namespace std::chrono_literals;

SourceThread::SourceThread(std::unique_ptr<TrackerSource> source, std::uint8_t roles, TrackerInputs& inputs,
                           std::string name, Publisher* status_out, std::uint32_t index, std::int64_t max_sample_age_ns,
                           LoopStats* stats)
    : source_(std::move(source)),
      roles_(roles),
      inputs_(inputs),
      name_(name.empty() ? std::string(source_->name()) : std::move(name)),
      status_out_(status_out),
      index_(index),
      stats_(stats),
      status_(source_->status())
{
    windows_.fill(SampleWindow(max_sample_age_ns));
}

void SourceThread::report(const DeviceStatus& status)
{
    if (status_out_) status_out_->set_source_status(index_, name_, status);
}

void SourceThread::count_refusal(int role, Refusal refusal)
{
    if (stats_) stats_->count_refusal(role, refusal);
    if (status_out_) status_out_->add_refusal(role, refusal);
}

SourceThread::~SourceThread()
{
    if (thread_.joinable()) {
        thread_.request_stop();
        thread_.join();
    }
}

void SourceThread::start(const RealtimeConfig& realtime, int priority)
{
    thread_ = std::jthread([this, realtime, priority](std::stop_token stop) {
        make_thread_realtime(realtime, priority, std::string(source_->name()) + " driver");
        try {
            run(stop);
        } catch (const std::exception& e) {
            // No exception may end the daemon: this source stops, its trackers
            // go lost (no fresh samples), and the reason is shown.
            const DeviceStatus failed{DeviceState::Error, std::string("stopped on an unexpected error: ") + e.what()};
            log(LogLevel::Error, name_ + ": " + failed.message);
            std::lock_guard lock(status_mutex_);
            status_ = failed;
            report(failed);
        }
    });
}

DeviceStatus SourceThread::status() const
{
    std::lock_guard lock(status_mutex_);
    return status_;
}

void SourceThread::run(std::stop_token stop)
{
    TrackerFrame frame;
    DeviceStatus last = status_;
    report(last);
    std::uint8_t last_mask = 0;
    int polls_since_status = 0;
    while (!stop.stop_requested()) {
        // A short timeout keeps stop (and reload) prompt.
        const PollResult result = source_->poll(frame, 20ms);
        bool mask_changed = false;
        if (result == PollResult::Frame) {
            for (int r = 0; r < kTrackerRoleCount; ++r) {
                // A role the frame did not measure anew keeps its last sample, which ages.
                if (!(roles_ & frame.updated_mask & role_bit(r))) continue;
                const std::int64_t measured = frame.measured_ns(r);
                inputs_[r].publish({frame.trackers[r], measured, windows_[r].next(measured)});
                count_refusal(r, frame.refusals[r]);
            }
            if (first_sample_ns_.load(std::memory_order_relaxed) == 0)
                first_sample_ns_.store(frame.timestamp_ns, std::memory_order_release);
            mask_changed = frame.validity_mask() != last_mask;
            last_mask = frame.validity_mask();
        }
        // Status strings are built by the source: ask when trackers come or go,
        // and about once a second while streaming.
        if (result == PollResult::Frame && !mask_changed && ++polls_since_status < 60) continue;
        polls_since_status = 0;
        DeviceStatus now = source_->status();
        if (now.state != last.state || now.message != last.message) {
            log(now.state == DeviceState::Connected ? LogLevel::Info : LogLevel::Warning,
                std::string(source_->name()) + ": " + std::string(device_state_name(now.state)) + ": " + now.message);
            report(now);
            last = now;
        }
        {
            std::lock_guard lock(status_mutex_);
            status_ = std::move(now);
        }
        if (result == PollResult::Finished) return;  // its trackers stay lost from now on
        if (result == PollResult::Error) std::this_thread::sleep_for(200ms);
    }
}

std::uint8_t roles_fed_by(const DaemonConfig& config, int index)
{
    std::uint8_t roles = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (config.roles[r] && config.roles[r]->source == index) roles |= role_bit(r);
    return roles;
}

Result<std::unique_ptr<TrackerSource>> make_source(const DaemonConfig& config, int index,
                                                   std::shared_ptr<drivers::RuntimeDevices> runtime)
{
    const SourceConfig& source = config.sources[static_cast<std::size_t>(index)];
    if (source.runtime()) {
        if (!runtime) return Error{"[sources." + source.name + "] needs [outputs.solarxr] enabled"};
        drivers::RuntimeSource::DeviceOfRole device_of_role{};
        for (int r = 0; r < kTrackerRoleCount; ++r)
            if (roles_fed_by(config, index) & role_bit(r)) device_of_role[r] = config.roles[r]->sensor;
        return std::unique_ptr<TrackerSource>(
            std::make_unique<drivers::RuntimeSource>(std::move(runtime), device_of_role, source.name));
    }
    const std::uint8_t roles = roles_fed_by(config, index);
    if (const drivers::DeviceOptions* device = source.device()) {
        drivers::DeviceOptions options = *device;
        for (int r = 0; r < kTrackerRoleCount; ++r)
            options.placement.sensor_of_role[r] = (roles & role_bit(r)) ? config.roles[r]->device_sensor : -1;
        Result<std::unique_ptr<drivers::DeviceDriver>> driver = drivers::make_device_driver(source.name, options);
        if (!driver) return Error{"[sources." + source.name + "] " + driver.error().message};
        return std::unique_ptr<TrackerSource>(std::move(*driver));
    }
    const ReplaySettings& settings = *source.replay();
    Result<replay::Recording> recording = replay::read_recording(settings.file);
    if (!recording) return Error{"[sources." + source.name + "] " + recording.error().message};
    const Result<replay::LossSpec> loss = replay::parse_loss_spec(settings.loss);
    if (!loss) return loss.error();
    replay::ReplayOptions options;
    options.pacing = replay::Pacing::RealTime;
    options.loop = settings.loop;
    options.loss = *loss;
    options.seed = settings.seed;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        if (!(roles & role_bit(r))) continue;
        options.tracker_of_role[r] = config.roles[r]->sensor;
        options.with_pelvis = options.with_pelvis || config.roles[r]->sensor == TrackerRole::Pelvis;
    }
    return std::unique_ptr<TrackerSource>(std::make_unique<replay::ReplaySource>(std::move(*recording), options));
}

}  // namespace relia::daemon
