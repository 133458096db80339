// SPDX-License-Identifier: Apache-2.0
// relia calibrate: asks the running reliad to measure the user standing still
// and then in the second pose (RELIA_CALIBRATE_SIGNAL), shows each pose's
// prompt, and says what it measured, or why it refused.
#include "commands.hpp"

#include "relia/core/result.hpp"
#include "relia/core/unique_fd.hpp"
#include "relia/model/calibration.hpp"
#include "relia/relia_client.h"

#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>

namespace relia::cli {
namespace {

using namespace std::chrono_literals;

// The segment names the pid to signal, and anyone who can write a segment
// reliad's readers trust (its service user) can name any process there. So
// the process must hold this very segment open, and run as its owner: only
// the publisher does. A pidfd pins the process between the checks and the
// signal, so a pid reused meanwhile is never signalled.
Status signal_publisher(const relia_client& client, int signal, int value)
{
    const pid_t pid = client.header->publisher_pid;
    const std::string who = "pid " + std::to_string(pid) + ", named by the segment";
    struct stat segment {};
    if (pid <= 0 || fstat(client.fd, &segment) != 0) return Error{"the segment names no publisher (" + who + ")"};
    const UniqueFd process(static_cast<int>(syscall(SYS_pidfd_open, pid, 0)));
    if (!process) return Error{"cannot reach reliad (" + who + "): " + std::strerror(errno)};
    const std::filesystem::path proc = "/proc/" + std::to_string(pid);
    struct stat owner {};
    if (stat(proc.c_str(), &owner) != 0 || owner.st_uid != segment.st_uid)
        return Error{"not signalling " + who + ": it is not run by the segment's owner (uid " +
                     std::to_string(segment.st_uid) + "); is another program publishing under this name?"};
    bool holds_segment = false;
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(proc / "fd", error)) {
        struct stat open_file {};
        if (stat(entry.path().c_str(), &open_file) == 0 && open_file.st_dev == segment.st_dev &&
            open_file.st_ino == segment.st_ino) {
            holds_segment = true;
            break;
        }
    }
    if (!holds_segment)
        return Error{"not signalling " + who + ": it does not publish the segment" +
                     (error ? " (cannot look: " + error.message() + ")" : std::string())};
    siginfo_t info{};
    info.si_signo = signal;
    info.si_code = SI_QUEUE;
    info.si_pid = getpid();
    info.si_uid = getuid();
    info.si_value.sival_int = value;
    if (syscall(SYS_pidfd_send_signal, process.get(), signal, &info, 0) != 0)
        return Error{errno == EPERM ? "not allowed to signal reliad (" + who +
                                          ", another user's): run this as that user, or with sudo"
                                    : "cannot reach reliad (" + who + "): " + std::strerror(errno)};
    return Ok{};
}

struct CalibrateOptions {
    std::string name = RELIA_DEFAULT_NAME;
    double height = 0;  // metres; 0: measured
    double delay = 3;   // seconds to get into the stance
};

int calibrate(const CalibrateOptions& options)
{
    relia_client client;
    int state = RELIA_NOT_FOUND;
    for (auto give_up = std::chrono::steady_clock::now() + 2s;
         (state = relia_open(&client, options.name.c_str())) != RELIA_OK && std::chrono::steady_clock::now() < give_up;)
        std::this_thread::sleep_for(50ms);
    if (state != RELIA_OK) fail("no reliad publishes '" + options.name + "': start it first (relia watch shows why)");
    relia_source_status status{};
    if (relia_read_calibration(&client, &status) != RELIA_OK)
        fail("this reliad is older than calibration (shared-memory ABI 1.4): update it");

    std::printf("Stand straight, arms down at your sides, palms in, and look ahead.\n");
    for (int left = static_cast<int>(std::lround(options.delay)); left > 0; --left) {
        std::printf("  %d...\n", left);
        std::fflush(stdout);
        std::this_thread::sleep_for(1s);
    }
    const std::uint32_t before = status.sequence;
    if (Status sent =
            signal_publisher(client, RELIA_CALIBRATE_SIGNAL, static_cast<int>(std::lround(options.height * 1000.0)));
        !sent)
        fail(sent.error().message);
    std::printf("Hold still for %.0f s; then a second pose of %.1f s, as asked.\n", model::kCalibrationSeconds,
                model::kPivotSeconds);
    std::fflush(stdout);
    // Measuring (each pose's prompt as reliad gives it), then the outcome (a
    // reload applies it: allow for a model load).
    bool measuring = false;
    std::uint32_t prompted = before;
    const auto give_up = std::chrono::steady_clock::now() +
                         std::chrono::duration<double>(model::kCalibrationSeconds + model::kPivotSeconds) + 30s;
    while (std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(20ms);
        if (relia_read_calibration(&client, &status) != RELIA_OK || status.sequence == before) continue;
        if (status.state == RELIA_CALIBRATION_CAPTURING && status.sequence != prompted) {
            std::printf("  %s\n", status.message);
            std::fflush(stdout);
            prompted = status.sequence;
        }
        measuring = measuring || status.state == RELIA_CALIBRATION_CAPTURING;
        if (!measuring) continue;
        if (status.state == RELIA_CALIBRATION_APPLIED) {
            std::printf("calibrated: %s\n", status.message);
            relia_close(&client);
            return 0;
        }
        if (status.state == RELIA_CALIBRATION_REFUSED) {
            std::fprintf(stderr, "relia calibrate: refused: %s\n", status.message);
            relia_close(&client);
            return 1;
        }
    }
    relia_close(&client);
    fail(measuring ? "reliad did not finish the calibration: see its log" : "reliad did not start measuring");
}

}  // namespace

void add_calibrate_command(CLI::App& app)
{
    auto options = std::make_shared<CalibrateOptions>();
    CLI::App* command = app.add_subcommand("calibrate",
                                           "measure your height, the floor and how each tracker sits: stand still 3 s, "
                                           "then look around and roll your wrists 2.5 s");
    command->add_option("--name", options->name, "output name of the reliad to calibrate")->capture_default_str();
    command->add_option("--height", options->height, "your height in metres: then the floor is measured instead")
        ->check(CLI::Range(1.0, 2.3));
    command->add_option("--delay", options->delay, "seconds to get into position first")
        ->check(CLI::Range(0.0, 60.0))
        ->capture_default_str();
    command->callback([options] { finish(calibrate(*options)); });
}

}  // namespace relia::cli
