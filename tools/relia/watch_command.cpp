// SPDX-License-Identifier: Apache-2.0
// relia watch: the live output of reliad for a person, updated in place.
#include "commands.hpp"
#include "skeleton_view.hpp"
#include "watch_screen.hpp"

#include "relia/core/skeleton.hpp"
#include "relia/relia_client.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace relia::cli {
namespace {

struct WatchOptions {
    std::string name = RELIA_DEFAULT_NAME;
    long frames = 0;     // stop after this many frames; 0 = never
    double seconds = 0;  // stop after this long; 0 = never
    bool view = false;   // draw the skeleton too
};

const char* attach_problem(int state)
{
    switch (state) {
        case RELIA_NOT_FOUND: return "waiting for reliad to publish";
        case RELIA_DEAD: return "reliad died or hung; waiting for it to come back";
        case RELIA_PERMISSION:
            return "not allowed to read it: add yourself to the daemon's group (relia) and log in again";
        case RELIA_INCOMPATIBLE:
            return "not a segment this relia can read (another ABI major version, a damaged layout, or writable by "
                   "others)";
        case RELIA_UNTRUSTED:
            return "owned by a user other than root, you or relia: another user may be forging it; remove it as "
                   "root";
        default: return "no frame yet";
    }
}

int watch(const WatchOptions& options)
{
    const bool terminal = isatty(STDOUT_FILENO);
    relia_client client;
    relia_open(&client, options.name.c_str());
    const auto start = std::chrono::steady_clock::now();
    auto next_display = start;
    std::uint64_t last_frame = 0, last_epoch = 0;
    long frames_seen = 0;
    std::vector<std::int64_t> arrivals;  // read times of the frames in the last second
    double latency_ms = 0;
    int last_state = -1;
    relia_frame frame;
    for (;;) {
        const auto now = std::chrono::steady_clock::now();
        if (options.seconds > 0 && now - start >= std::chrono::duration<double>(options.seconds)) break;
        const int state = relia_read_latest(&client, &frame);
        if (state == RELIA_INCOMPATIBLE || state == RELIA_UNTRUSTED) {
            std::fprintf(stderr, "relia watch: the output '%s' is %s\n", options.name.c_str(), attach_problem(state));
            relia_close(&client);
            return 1;
        }
        if (state == RELIA_OK && (frame.frame_number != last_frame || client.epoch != last_epoch)) {
            if (client.epoch != last_epoch && last_epoch != 0)
                std::printf("reliad restarted (epoch %016llx); following the new one\n",
                            static_cast<unsigned long long>(client.epoch));
            const std::int64_t read_ns = relia_now_ns();
            latency_ms = static_cast<double>(read_ns - frame.sample_time_ns) / 1e6;
            arrivals.push_back(read_ns);
            arrivals.erase(arrivals.begin(), std::find_if(arrivals.begin(), arrivals.end(),
                                                          [&](std::int64_t t) { return t > read_ns - 1'000'000'000; }));
            last_frame = frame.frame_number;
            last_epoch = client.epoch;
            ++frames_seen;
        }
        const bool done = options.frames > 0 && frames_seen >= options.frames;
        if (now >= next_display || done || (state != RELIA_OK && state != last_state)) {
            if (state == RELIA_OK) {
                std::string text = watch_screen(client, frame, static_cast<double>(arrivals.size()), latency_ms);
                if (options.view)
                    for (const std::string& row : skeleton_view(frame)) text += row + "\n";
                std::printf("%s%s", terminal ? "\033[H\033[J" : "", text.c_str());
            } else if (state != last_state) {
                std::printf("the output '%s' (%s/%s, or $XDG_RUNTIME_DIR/%s/%s): %s\n", options.name.c_str(),
                            RELIA_SYSTEM_DIR, options.name.c_str(), RELIA_USER_SUBDIR, options.name.c_str(),
                            attach_problem(state));
            }
            std::fflush(stdout);
            last_state = state;
            next_display = now + std::chrono::milliseconds(terminal ? 100 : 1000);
        }
        if (done) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    relia_close(&client);
    return 0;
}

}  // namespace

void add_watch_command(CLI::App& app)
{
    auto options = std::make_shared<WatchOptions>();
    CLI::App* command = app.add_subcommand("watch", "show reliad's live output: rate, latency, trackers, joints");
    command->add_option("--name", options->name, "output name (/run/relia/NAME, or $XDG_RUNTIME_DIR/relia/NAME)")
        ->capture_default_str();
    command->add_option("--frames", options->frames, "stop after this many frames (default: never)");
    command->add_option("--seconds", options->seconds, "stop after this many seconds (default: never)");
    command->add_flag("--view", options->view, "draw the body, from the front and the side");
    command->callback([options] { finish(watch(*options)); });
}

}  // namespace relia::cli
