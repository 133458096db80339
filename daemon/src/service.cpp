// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/service.hpp"

#include "relia/core/log.hpp"
#include "relia/daemon/realtime.hpp"
#include "relia/model/weights.hpp"

#include <algorithm>
#include <cmath>

namespace relia::daemon {

using namespace std::chrono_literals;

struct Service::Pipeline {
    // Before the loop: it holds pointers to them. Shared: a reload that keeps
    // the SolarXR server's sockets hands it (and the runtime's devices) on.
    std::vector<std::shared_ptr<outputs::FrameOutput>> outputs;
    std::shared_ptr<outputs::SolarxrServer> solarxr;  // also the runtime source's transport
    std::string solarxr_socket_dir;                   // where it listens
    std::shared_ptr<drivers::RuntimeDevices> runtime;
    std::unique_ptr<TickLoop> loop;
    std::vector<std::unique_ptr<SourceThread>> sources;
    std::atomic<bool> stop{false};
    std::thread thread;
};

namespace {

// The loop's first tick: a quarter period after the first sample, so a source
// running at the loop's rate lands well inside each period instead of racing
// the tick; now, when no sample comes within `max_wait_ns`. The heartbeat goes
// on while it waits, so readers never take a waiting daemon for a dead one.
std::int64_t first_tick(const std::vector<std::unique_ptr<SourceThread>>& sources, std::int64_t period_ns,
                        std::int64_t max_wait_ns, Publisher& publisher)
{
    const std::int64_t give_up = monotonic_now_ns() + max_wait_ns;
    for (std::int64_t now = monotonic_now_ns(); now < give_up; now = monotonic_now_ns()) {
        for (const auto& source : sources) {
            if (const std::int64_t first = source->first_sample_ns()) {
                std::int64_t tick = first + period_ns / 4;
                while (tick < monotonic_now_ns()) tick += period_ns;
                return tick;
            }
        }
        publisher.heartbeat(now);
        std::this_thread::sleep_for(1ms);
    }
    return monotonic_now_ns();
}

// How long the first tick waits for a source: at start, half a second; on a
// reload, one period, so the published frames are never more than a period
// or two older than the heartbeat says.
constexpr std::int64_t kStartWaitNs = 500'000'000;

}  // namespace

Status check_environment(const DaemonConfig& config)
{
    std::string problems;
    const auto note = [&](const Status& s) {
        if (!s) problems += (problems.empty() ? "" : "\n") + s.error().message;
    };
    note(check_output(config.output));
    if (const outputs::SolarxrConfig* solarxr = config.solarxr()) {
        const Result<std::filesystem::path> dir = outputs::solarxr_socket_dir(*solarxr);
        note(dir ? Status(Ok{}) : Status(dir.error()));
    }
    if (!problems.empty()) return Error{problems};
    return Ok{};
}

Result<std::unique_ptr<Service>> Service::start(const DaemonConfig& config)
{
    Result<Publisher> publisher = Publisher::create(config.output, config.published_rate(), config.configured_mask());
    if (!publisher) return publisher.error();
    auto service = std::make_unique<Service>(config, std::move(*publisher));
    Result<std::unique_ptr<Pipeline>> pipeline = service->prepare(config);
    if (!pipeline) return pipeline.error();
    service->pipeline_ = std::move(*pipeline);
    service->launch(*service->pipeline_, config.realtime, kStartWaitNs);
    return service;
}

Service::Service(const DaemonConfig& config, Publisher publisher) : config_(config), publisher_(std::move(publisher)) {}

Service::~Service() { halt(); }

Result<std::unique_ptr<Service::Pipeline>> Service::prepare(const DaemonConfig& config)
{
    const std::filesystem::path model_file = config.model_file();
    Result<model::Animator> animator = model::Animator::load(model_file, config.kernels());
    if (!animator) return animator.error();
    animator->set_grounding(config.grounding);
    animator->set_floor(config.floor() / config.input_calibration().scale());  // in the model's body size
    if (std::abs(config.frame_rate - 60.0) > 1e-6)
        log_warning("frame_rate = " + std::to_string(config.frame_rate) +
                    " Hz, but the model was trained at 60 Hz: expect worse motion");

    auto pipeline = std::make_unique<Pipeline>();
    // A running server on the same sockets goes on serving (its runtime stays
    // connected: the driver connects once a session); binding them again
    // would find it listening there.
    const outputs::SolarxrConfig* solarxr = config.solarxr();
    const Result<std::filesystem::path> solarxr_dir =
        solarxr ? outputs::solarxr_socket_dir(*solarxr) : Result<std::filesystem::path>(std::filesystem::path());
    if (solarxr && solarxr_dir && pipeline_ && pipeline_->solarxr &&
        solarxr_dir->string() == pipeline_->solarxr_socket_dir) {
        pipeline->solarxr = pipeline_->solarxr;
        pipeline->solarxr_socket_dir = pipeline_->solarxr_socket_dir;
        pipeline->runtime = pipeline_->runtime;
    }
    // The runtime's headset and controllers, from the SolarXR server to a solarxr source.
    if (solarxr && !pipeline->runtime) pipeline->runtime = std::make_shared<drivers::RuntimeDevices>();
    const std::shared_ptr<drivers::RuntimeDevices>& runtime = pipeline->runtime;
    for (std::size_t s = 0; s < config.sources.size(); ++s) {
        const int index = static_cast<int>(s);
        const std::uint8_t roles = roles_fed_by(config, index);
        if (!roles) {
            log_warning("[sources." + config.sources[s].name + "] feeds no role; not started");
            continue;
        }
        Result<std::unique_ptr<TrackerSource>> source = make_source(config, index, runtime);
        if (!source) return source.error();
        pipeline->sources.push_back(
            std::make_unique<SourceThread>(std::move(*source), roles, inputs_, config.sources[s].name, &publisher_,
                                           static_cast<std::uint32_t>(pipeline->sources.size()),
                                           std::llround(config.sources[s].max_sample_age_ms * 1e6), &stats_));
    }
    const OutputContext context{config.body_height(), runtime};
    for (const OutputSettings& settings : config.outputs) {
        const bool is_solarxr = std::holds_alternative<outputs::SolarxrConfig>(settings);
        if (is_solarxr && pipeline->solarxr) {  // kept from the last configuration
            pipeline->outputs.push_back(pipeline->solarxr);
            continue;
        }
        Result<std::shared_ptr<outputs::FrameOutput>> opened = open_output(settings, context);
        if (!opened) return opened.error();
        if (is_solarxr) {
            pipeline->solarxr = std::dynamic_pointer_cast<outputs::SolarxrServer>(*opened);
            pipeline->solarxr_socket_dir = solarxr_dir->string();
        }
        pipeline->outputs.push_back(std::move(*opened));
    }
    std::vector<outputs::FrameOutput*> outputs;
    for (const auto& output : pipeline->outputs) outputs.push_back(output.get());
    pipeline->loop = std::make_unique<TickLoop>(std::move(*animator), config, publisher_, inputs_, stats_,
                                                std::move(outputs), &step_samples_);
    return pipeline;
}

void Service::launch(Pipeline& pipeline, const RealtimeConfig& realtime, std::int64_t max_wait_ns)
{
    publisher_.set_source_count(static_cast<std::uint32_t>(pipeline.sources.size()));
    // Drivers one step below the loop: a sample late by a quarter period misses its tick.
    for (auto& source : pipeline.sources) source->start(realtime, std::max(1, realtime.priority - 1));
    pipeline.thread = std::thread([this, &pipeline, realtime, max_wait_ns] {
        make_thread_realtime(realtime, realtime.priority, "loop");
        try {
            const std::int64_t period = pipeline.loop->period_ns();
            pipeline.loop->run(first_tick(pipeline.sources, period, max_wait_ns, publisher_), pipeline.stop);
        } catch (const std::exception& e) {
            // The heartbeat and the watchdog stop with the loop: readers see
            // the daemon as dead and systemd restarts it.
            log_error(std::string("the loop stopped on an unexpected error: ") + e.what());
        }
    });
}

void Service::halt()
{
    if (!pipeline_) return;
    pipeline_->stop.store(true);
    if (pipeline_->thread.joinable()) pipeline_->thread.join();
    pipeline_.reset();  // joins the source threads
}

void Service::build(const DaemonConfig& config, std::unique_ptr<Pipeline>& pipeline, Status& outcome)
{
    Result<std::unique_ptr<Pipeline>> prepared = prepare(config);
    if (prepared)
        pipeline = std::move(*prepared);
    else
        outcome = prepared.error();
}

Status Service::reload(const DaemonConfig& config, const std::function<void()>& while_waiting)
{
    if (config.output.name != config_.output.name || config.output.mode != config_.output.mode ||
        config.output.group != config_.output.group || config.output.slots != config_.output.slots ||
        config.frame_rate != config_.frame_rate || config.output_rate != config_.output_rate)
        log_warning("reload: [output], frame_rate and output_rate changes take effect at the next restart; keeping " +
                    publisher_.path());
    DaemonConfig applied = config;
    applied.output = config_.output;
    applied.frame_rate = config_.frame_rate;
    applied.output_rate = config_.output_rate;
    // The new pipeline (the model above all, seconds for a large one) is
    // built off this thread while the running one keeps publishing and the
    // caller keeps the watchdog fed.
    Status outcome = Ok{};
    std::unique_ptr<Pipeline> next;
    std::atomic<bool> built{false};
    std::thread builder([&] {
        build(applied, next, outcome);
        built.store(true, std::memory_order_release);
    });
    for (int waited_ms = 0; !built.load(std::memory_order_acquire); ++waited_ms) {
        std::this_thread::sleep_for(1ms);
        if (waited_ms % 20 == 19) while_waiting();
    }
    builder.join();
    if (!outcome) return outcome.error();
    halt();
    pipeline_ = std::move(next);
    if (pipeline_->solarxr) pipeline_->solarxr->set_height(applied.body_height());
    publisher_.set_configured_mask(applied.configured_mask());
    config_ = applied;
    set_log_level(config_.log_level);
    launch(*pipeline_, config_.realtime, static_cast<std::int64_t>(1e9 / config_.frame_rate));
    return Ok{};
}

void Service::publish_output_status()
{
    const std::uint32_t count = pipeline_ ? static_cast<std::uint32_t>(pipeline_->outputs.size()) : 0;
    for (std::uint32_t i = 0; i < count; ++i) {
        const outputs::FrameOutput& output = *pipeline_->outputs[i];
        publisher_.set_output_status(i, output.name(), output.connected(), output.describe());
    }
    publisher_.set_output_count(count);
}

std::string Service::status_line() const
{
    std::string line =
        std::to_string(static_cast<int>(std::lround(config_.published_rate()))) + " Hz to " + publisher_.path() + ":";
    const std::uint32_t mask = stats_.last_mask.load(std::memory_order_relaxed);
    const std::uint32_t configured = config_.configured_mask();
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        if (!(configured & role_bit(r))) continue;
        line += " " + std::string(kTrackerRoleNames[r]) + ((mask & role_bit(r)) ? " ok" : " lost");
    }
    line += "; frames " + std::to_string(stats_.ticks.load()) + ", overruns " + std::to_string(stats_.overruns.load());
    if (const std::uint64_t held = stats_.held_frames.load()) line += ", held " + std::to_string(held);
    if (const std::string refused = stats_.describe_refusals(); !refused.empty()) line += "; refused " + refused;
    if (pipeline_) {
        for (const auto& output : pipeline_->outputs) line += "; " + output->describe();
        for (const auto& source : pipeline_->sources) {
            const DeviceStatus status = source->status();
            line += "; " + source->name() + " " + std::string(device_state_name(status.state));
            if (status.state != DeviceState::Connected && !status.message.empty()) line += " (" + status.message + ")";
        }
    }
    return line;
}

}  // namespace relia::daemon
