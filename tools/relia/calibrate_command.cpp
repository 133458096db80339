// relia calibrate: asks the running reliad to measure the user standing still
// (RELIA_CALIBRATE_SIGNAL) and says what it measured, or why it refused.
#include "commands.hpp"

#include "relia/model/calibration.hpp"
#include "relia/relia_client.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

namespace relia::cli {
namespace {

using namespace std::chrono_literals;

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
    const pid_t pid = client.header->publisher_pid;

    std::printf("Stand straight, arms down at your sides, palms in, and look ahead.\n");
    for (int left = static_cast<int>(std::lround(options.delay)); left > 0; --left) {
        std::printf("  %d...\n", left);
        std::fflush(stdout);
        std::this_thread::sleep_for(1s);
    }
    const std::uint32_t before = status.sequence;
    sigval value{};
    value.sival_int = static_cast<int>(std::lround(options.height * 1000.0));
    if (sigqueue(pid, RELIA_CALIBRATE_SIGNAL, value) != 0)
        fail(errno == EPERM ? "not allowed to signal reliad (pid " + std::to_string(pid) +
                                  ", another user's): run this as that user, or with sudo"
                            : "cannot reach reliad (pid " + std::to_string(pid) + "): " + std::strerror(errno));
    std::printf("Hold still for %.0f s...\n", model::kCalibrationSeconds);
    std::fflush(stdout);
    // Measuring, then the outcome (a reload applies it: allow for a model load).
    bool measuring = false;
    const auto give_up =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(model::kCalibrationSeconds) + 30s;
    while (std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(20ms);
        if (relia_read_calibration(&client, &status) != RELIA_OK || status.sequence == before) continue;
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
    CLI::App* command =
        app.add_subcommand("calibrate", "measure your height, the floor and how each tracker sits: stand still 3 s");
    command->add_option("--name", options->name, "output name of the reliad to calibrate")->capture_default_str();
    command->add_option("--height", options->height, "your height in metres: then the floor is measured instead")
        ->check(CLI::Range(1.0, 2.3));
    command->add_option("--delay", options->delay, "seconds to get into position first")
        ->check(CLI::Range(0.0, 60.0))
        ->capture_default_str();
    command->callback([options] { finish(calibrate(*options)); });
}

}  // namespace relia::cli
