// SPDX-License-Identifier: Apache-2.0
// reliad: the tracking daemon. Reads the configuration, publishes the body
// over shared memory at a fixed rate, speaks the systemd notify protocol;
// SIGTERM/SIGINT stop it, SIGHUP reloads the configuration, SIGUSR1
// (RELIA_CALIBRATE_SIGNAL, from `relia calibrate`) calibrates the user.
#include "relia/core/log.hpp"
#include "relia/daemon/calibration_file.hpp"
#include "relia/daemon/calibration_session.hpp"
#include "relia/daemon/notify.hpp"
#include "relia/daemon/service.hpp"
#include "relia/model/kernels.hpp"
#include "relia/model/weights.hpp"
#include "relia/relia_client.h"

#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <ctime>
#include <sys/mman.h>
#include <unistd.h>

namespace {

using namespace relia;
using namespace relia::daemon;
using namespace std::chrono_literals;

struct Options {
    std::string config_file;
    bool check = false;
};

relia::Result<DaemonConfig> read_configuration_file(const Options& options)
{
    if (!options.config_file.empty()) return load_config(options.config_file);
    const std::filesystem::path file = default_config_path();
    std::error_code unreadable;  // a folder we may not search: then there is no file to read either
    if (std::filesystem::exists(file, unreadable)) return load_config(file);
    DaemonConfig config = default_config();
    config.origin = "built-in defaults (no " + file.string() + ")";
    return config;
}

// The configuration and the user's calibration beside it (a bad calibration
// file is no reason not to track: it is said, and left out).
relia::Result<DaemonConfig> read_configuration(const Options& options)
{
    relia::Result<DaemonConfig> config = read_configuration_file(options);
    if (!config) return config;
    if (relia::Status attached = attach_calibration(*config); !attached)
        log_warning("calibration: " + attached.error().message);
    return config;
}

// What the segment says of the calibration in use (`relia watch`, `relia calibrate`).
void publish_calibration(Service& service)
{
    const DaemonConfig& config = service.config();
    if (config.calibration)
        service.publisher().set_calibration_status(
            RELIA_CALIBRATION_APPLIED,
            config.calibration->describe() + " (" + config.calibration_path().string() + ")");
    else
        service.publisher().set_calibration_status(RELIA_CALIBRATION_NONE,
                                                   "not calibrated: the configuration's height and offsets");
}

void lock_memory(const DaemonConfig& config)
{
    if (!config.realtime.enabled || !config.realtime.lock_memory) return;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        log_warning(std::string("realtime: cannot lock memory (") + std::strerror(errno) +
                    "); pages may be swapped out. Allow it with LimitMEMLOCK= or set [realtime] lock_memory = false");
}

// Signals are taken by the main thread alone, with sigtimedwait; every
// thread started after this inherits the block.
sigset_t block_signals()
{
    // A log on a pipe nobody reads (a stopped journal, `reliad | head`) must
    // not end the daemon: a failed write is no reason to stop tracking.
    std::signal(SIGPIPE, SIG_IGN);
    sigset_t signals;
    sigemptyset(&signals);
    for (int s : {SIGTERM, SIGINT, SIGHUP, RELIA_CALIBRATE_SIGNAL}) sigaddset(&signals, s);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    return signals;
}

// SIGHUP: a new configuration replaces the running one, or the running one stays.
// Supervision between signals: the watchdog is fed only while the loop is
// ticking, overruns are logged, the STATUS line is refreshed every 5 s.
class Supervisor {
public:
    explicit Supervisor(const Notifier& notifier) : notifier_(notifier)
    {
        const auto watchdog = notifier.watchdog_interval();
        wake_ = watchdog ? std::min<std::chrono::nanoseconds>(*watchdog / 2, 1s) : 1s;
    }

    timespec wake_interval() const
    {
        return {static_cast<time_t>(wake_.count() / 1'000'000'000), static_cast<long>(wake_.count() % 1'000'000'000)};
    }

    void check(Service& service, bool reloaded)
    {
        // By the clock, not by wakes: a calibration wakes the thread every few ms.
        const auto now = std::chrono::steady_clock::now();
        const LoopStats& stats = service.stats();
        const std::uint64_t ticks = stats.ticks.load(std::memory_order_acquire);
        if (ticks != ticks_seen_ && now - watchdog_fed_ >= wake_ / 2) {
            notifier_.send("WATCHDOG=1");
            watchdog_fed_ = now;
            ticks_seen_ = ticks;
        }
        const std::uint64_t overruns = stats.overruns.load();
        if (overruns != overruns_logged_) {
            log_warning(std::to_string(overruns - overruns_logged_) + " ticks overran their period (" +
                        std::to_string(overruns) + " in all): the machine is too busy or the model too slow");
            overruns_logged_ = overruns;
        }
        if (now - outputs_published_ >= 250ms || reloaded) {
            service.publish_output_status();
            outputs_published_ = now;
        }
        if (now - status_sent_ >= 5s || reloaded) {
            notifier_.send("STATUS=" + service.status_line());
            log_debug(service.status_line());
            status_sent_ = now;
        }
    }

private:
    const Notifier& notifier_;
    std::chrono::nanoseconds wake_;
    std::uint64_t ticks_seen_ = 0, overruns_logged_ = 0;
    std::chrono::steady_clock::time_point status_sent_{}, outputs_published_{}, watchdog_fed_{};
};

// Whatever a reload throws (it should return errors, but it allocates and
// calls libraries) is a failed reload, never the end of the daemon.
relia::Status try_reload(const Options& options, Service& service, Supervisor& supervisor,
                         relia::Result<DaemonConfig>& next)
{
    try {
        next = read_configuration(options);
        // The running loop goes on while the new model loads: keep feeding the watchdog.
        return next ? service.reload(*next, [&] { supervisor.check(service, false); }) : relia::Status(next.error());
    } catch (const std::exception& e) {
        return relia::Error{std::string("unexpected error: ") + e.what()};
    }
}

relia::Status reload(const Options& options, Service& service, Supervisor& supervisor, const Notifier& notifier)
{
    notifier.send("RELOADING=1");
    relia::Result<DaemonConfig> next = relia::Error{"not read"};
    relia::Status reloaded = try_reload(options, service, supervisor, next);
    if (reloaded)
        log_info("reloaded the configuration: " + next->origin);
    else
        log_error("reload failed, keeping the running configuration: " + reloaded.error().message);
    notifier.send("READY=1\nSTATUS=" + service.status_line());
    return reloaded;
}

// A finished capture: saved and applied by a reload (so the file is what
// runs, and it stays over reloads and restarts), or refused with the reason,
// the calibration before it kept.
void finish_calibration(const relia::Result<model::Calibration>& outcome, const Options& options, Service& service,
                        Supervisor& supervisor, const Notifier& notifier)
{
    const auto refuse = [&](const std::string& why) {
        log_warning("calibration refused: " + why);
        service.publisher().set_calibration_status(RELIA_CALIBRATION_REFUSED, why);
    };
    if (!outcome) return refuse(outcome.error().message);
    const std::filesystem::path file = service.config().calibration_path();
    if (file.empty()) return refuse("nowhere to keep it: set calibration_file in the configuration");
    // The reload that applies it would fail on a configuration broken since
    // the start: say so, and save nothing the running daemon does not use.
    if (relia::Result<DaemonConfig> now = read_configuration_file(options); !now)
        return refuse("not saved: the configuration is not valid now (" + now.error().message +
                      "); fix it, reload reliad and calibrate again");
    if (relia::Status saved = save_calibration(file, *outcome); !saved) return refuse(saved.error().message);
    log_info("calibration: " + outcome->describe() + ", saved to " + file.string());
    if (relia::Status reloaded = reload(options, service, supervisor, notifier); !reloaded)
        return refuse("saved to " + file.string() + ", but the reload failed (" + reloaded.error().message +
                      "); the previous calibration runs until reliad reloads");
    if (!service.config().calibration) return refuse("saved to " + file.string() + ", but the reload did not take it");
    publish_calibration(service);
}

void announce(const DaemonConfig& config, const Service& service, const Notifier& notifier)
{
    const Publisher& publisher = service.publisher();
    char epoch[32];
    std::snprintf(epoch, sizeof epoch, "%016llx", static_cast<unsigned long long>(publisher.epoch()));
    log_info("publishing " + publisher.path() + " (epoch " + epoch + ") with the model " +
             config.model_file().string() + " (kernels: " + config.kernels().describe() + ")");
    notifier.send("READY=1\nMAINPID=" + std::to_string(getpid()) + "\nSTATUS=" + service.status_line());
}

int run(const Options& options)
{
    const sigset_t signals = block_signals();
    const Notifier notifier = Notifier::from_environment();
    relia::Result<DaemonConfig> config = read_configuration(options);
    if (!config) {
        log_error("configuration: " + config.error().message);
        notifier.send("STATUS=bad configuration: " + config.error().message);
        return 1;
    }
    if (options.check) {
        // The file is valid; can this environment (this user, the unit's sandbox) give what it asks for?
        if (relia::Status ready = check_environment(*config); !ready) {
            std::fprintf(stderr, "%s: valid, but cannot start here:\n%s\n", config->origin.c_str(),
                         ready.error().message.c_str());
            return 1;
        }
        std::printf("%s: configuration is valid\n", config->origin.c_str());
        return 0;
    }
    set_log_level(config->log_level);
    log_info("configuration: " + config->origin);
    lock_memory(*config);

    relia::Result<std::unique_ptr<Service>> service = Service::start(*config);
    if (!service) {
        log_error(service.error().message);
        notifier.send("STATUS=failed to start: " + service.error().message);
        return 1;
    }
    announce(*config, **service, notifier);
    publish_calibration(**service);
    Supervisor supervisor(notifier);
    CalibrationSession calibration;
    // While a calibration captures, the loop's steps are taken as they come.
    constexpr timespec kCaptureWake{0, 5'000'000};
    for (;;) {
        const timespec timeout = calibration.capturing() ? kCaptureWake : supervisor.wake_interval();
        siginfo_t info{};
        const int signal = sigtimedwait(&signals, &info, &timeout);
        if (signal == SIGTERM || signal == SIGINT) {
            log_info(std::string("stopping on ") + (signal == SIGTERM ? "SIGTERM" : "SIGINT"));
            notifier.send("STOPPING=1");
            break;
        }
        if (signal == SIGHUP) {
            (void)reload(options, **service, supervisor, notifier);  // logged; the running one stays
            // A capture under way keeps its state: `relia calibrate` waits for its outcome, not this.
            if (!calibration.capturing()) publish_calibration(**service);
        }
        if (signal == RELIA_CALIBRATE_SIGNAL) {
            // sival_int: the user's height in mm, 0 (or a plain kill) to measure it.
            const int millimetres = info.si_code == SI_QUEUE ? info.si_value.sival_int : 0;
            calibration.start(millimetres > 0 ? std::optional(millimetres / 1000.0f) : std::nullopt, **service);
        }
        if (auto outcome = calibration.collect(**service))
            finish_calibration(*outcome, options, **service, supervisor, notifier);
        supervisor.check(**service, signal == SIGHUP);
    }
    service->reset();
    log_info("stopped");
    return 0;
}

}  // namespace

int main(int argc, char** argv)
{
    CLI::App app{"reliad: full-body tracking daemon. Publishes a 22-joint SMPL body over shared memory."};
    Options options;
    app.add_option("-c,--config", options.config_file,
                   "configuration file (default " + default_config_path().string() +
                       "; built-in defaults when that does not exist)");
    app.add_flag("--check", options.check, "check the configuration and exit");
    CLI11_PARSE(app, argc, argv);
    try {
        return run(options);
    } catch (const std::exception& e) {  // a last resort: say why, exit with a status systemd can act on
        log_error(std::string("stopping on an unexpected error: ") + e.what());
        return 1;
    }
}
