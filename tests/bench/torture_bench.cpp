// SPDX-License-Identifier: Apache-2.0
// reliad under abuse, as a command: reader processes hammering the shared
// memory for a while, then kill -9, SIGSTOP and SIGHUP cycles, with what
// the readers saw and how fast they noticed.
//
//   relia_torture [--seconds 600] [--readers 4] [--cycles 20]
//
// Phase 1 runs reliad (shipped model, replay driver) and `readers` C reader
// processes (check_reader) for `seconds`: reads, frames, gaps, and torn or
// NaN frames and frame numbers going back (each must be 0). Phase 2 repeats
// `cycles` times: kill -9 (time until a reader sees RELIA_DEAD, then until it
// reads the restarted daemon), SIGSTOP for 1 s (time until RELIA_DEAD, OK
// frames older than 200 ms meanwhile, which must be 0; recovery after
// SIGCONT), and SIGHUP (RELIA_DEAD reads during the reload, which must be 0).
// Exits 1 if any must-be-0 count is not.
#include "child_process.hpp"
#include "relia/relia_client.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace std::chrono_literals;
using relia::test::ChildProcess;

double ms_since(std::int64_t start_ns) { return static_cast<double>(relia_now_ns() - start_ns) / 1e6; }

// Polls until `done(state)` or `timeout`; the milliseconds it took, or -1.
template <class Done>
double poll_until(relia_client& client, Done done, std::chrono::milliseconds timeout)
{
    relia_frame frame;
    const std::int64_t start = relia_now_ns();
    while (ms_since(start) < static_cast<double>(timeout.count())) {
        if (done(relia_read_latest(&client, &frame), frame)) return ms_since(start);
        usleep(100);
    }
    return -1;
}

struct Stats {
    std::vector<double> values;
    void add(double v) { values.push_back(v); }
    void print(const char* what) const
    {
        if (values.empty()) return;
        std::vector<double> v = values;
        std::sort(v.begin(), v.end());
        std::printf("  %-44s median %7.1f ms   max %7.1f ms   (%zu)\n", what, v[v.size() / 2], v.back(), v.size());
    }
};

}  // namespace

int main(int argc, char** argv)
{
    double seconds = 600;
    int readers = 4, cycles = 20;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--seconds" && i + 1 < argc)
            seconds = std::atof(argv[++i]);
        else if (arg == "--readers" && i + 1 < argc)
            readers = std::atoi(argv[++i]);
        else if (arg == "--cycles" && i + 1 < argc)
            cycles = std::atoi(argv[++i]);
        else {
            std::fprintf(stderr, "usage: relia_torture [--seconds S] [--readers N] [--cycles N]\n");
            return 2;
        }
    }
    const std::string name = "relia-torture-" + std::to_string(getpid());
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
    std::filesystem::create_directories(dir);
    const std::string config = (dir / "reliad.toml").string();
    const auto write_config = [&](const char* loss) {
        std::ofstream(config) << "[output]\nname = \"" << name << "\"\n[realtime]\nenabled = false\n"
                              << "[sources.replay]\ndriver = \"replay\"\nloss = \"" << loss << "\"\n"
                              << "[roles.head]\nsource = \"replay\"\n[roles.left_hand]\nsource = \"replay\"\n"
                              << "[roles.right_hand]\nsource = \"replay\"\n";
    };
    write_config("none");
    const std::string log = (dir / "reliad.log").string();
    auto daemon = std::make_unique<ChildProcess>(std::vector<std::string>{RELIAD_PATH, "--config", config},
                                                 std::vector<std::string>{}, log);
    relia_client client;
    relia_open(&client, name.c_str());
    if (poll_until(
            client, [](int s, const relia_frame&) { return s == RELIA_OK; }, 10s) < 0) {
        std::fprintf(stderr, "reliad did not start: see %s\n", log.c_str());
        return 1;
    }

    // Phase 1: readers in their own processes.
    std::printf("phase 1: %d reader processes for %.0f s...\n", readers, seconds);
    std::fflush(stdout);
    std::vector<std::unique_ptr<ChildProcess>> children;
    for (int r = 0; r < readers; ++r)
        children.push_back(std::make_unique<ChildProcess>(
            std::vector<std::string>{CHECK_READER_PATH, name, std::to_string(seconds)}, std::vector<std::string>{},
            (dir / ("reader" + std::to_string(r) + ".log")).string()));
    unsigned long long frames = 0, reads = 0, gaps = 0;
    int failed_readers = 0;
    for (int r = 0; r < readers; ++r) {
        const auto status = children[r]->wait(std::chrono::milliseconds(static_cast<long>(seconds * 1000) + 30000));
        std::ifstream in(dir / ("reader" + std::to_string(r) + ".log"));
        const std::string text((std::istreambuf_iterator<char>(in)), {});
        unsigned long long f = 0, rd = 0, g = 0;
        std::sscanf(text.substr(text.rfind("frames ") == std::string::npos ? 0 : text.rfind("frames ")).c_str(),
                    "frames %llu reads %llu gaps %llu", &f, &rd, &g);
        frames += f, reads += rd, gaps += g;
        if (status != std::optional<int>(0)) {
            ++failed_readers;
            std::printf("  reader %d: %s", r, text.c_str());
        }
    }
    std::printf("  reads %llu, frames %llu, gaps %llu, readers that saw a torn, NaN or backward frame: %d\n", reads,
                frames, gaps, failed_readers);

    // Phase 2: cycles.
    std::printf("phase 2: %d cycles of kill -9, SIGSTOP and SIGHUP...\n", cycles);
    std::fflush(stdout);
    Stats kill_seen, restart_read, stop_seen, stop_recovered;
    long stale_ok = 0, dead_on_reload = 0;
    const auto ok = [](int s, const relia_frame&) { return s == RELIA_OK; };
    const auto dead = [](int s, const relia_frame&) { return s == RELIA_DEAD || s == RELIA_NOT_FOUND; };
    for (int cycle = 0; cycle < cycles; ++cycle) {
        daemon->signal(SIGKILL);
        kill_seen.add(poll_until(client, dead, 2s));
        daemon->wait(2s);
        const std::int64_t restarted = relia_now_ns();
        daemon = std::make_unique<ChildProcess>(std::vector<std::string>{RELIAD_PATH, "--config", config},
                                                std::vector<std::string>{}, log);
        if (poll_until(client, ok, 10s) >= 0) restart_read.add(ms_since(restarted));

        daemon->signal(SIGSTOP);
        const std::int64_t stopped = relia_now_ns();
        bool seen = false;
        relia_frame frame;
        while (ms_since(stopped) < 1000) {
            const int state = relia_read_latest(&client, &frame);
            if (state == RELIA_OK && relia_now_ns() - frame.publish_time_ns > 200'000'000) ++stale_ok;
            if (!seen && state == RELIA_DEAD) {
                stop_seen.add(ms_since(stopped));
                seen = true;
            }
            usleep(100);
        }
        daemon->signal(SIGCONT);
        stop_recovered.add(poll_until(client, ok, 2s));

        write_config(cycle % 2 ? "none" : "prolonged:40");
        daemon->signal(SIGHUP);
        const std::int64_t hup = relia_now_ns();
        while (ms_since(hup) < 700) {
            dead_on_reload += relia_read_latest(&client, &frame) == RELIA_DEAD;
            usleep(100);
        }
    }
    kill_seen.print("kill -9 -> reader sees it dead");
    restart_read.print("restart -> reader reads the new daemon");
    stop_seen.print("SIGSTOP -> reader sees it hung");
    stop_recovered.print("SIGCONT -> reader reads again");
    std::printf("  OK frames older than 200 ms from a stopped daemon: %ld\n", stale_ok);
    std::printf("  RELIA_DEAD reads during reloads: %ld\n", dead_on_reload);
    relia_close(&client);
    daemon->signal(SIGTERM);
    daemon->wait(5s);
    const bool clean = failed_readers == 0 && stale_ok == 0 && dead_on_reload == 0 && frames > 0;
    std::printf("%s\n", clean ? "torture passed" : "torture FAILED");
    if (clean) std::filesystem::remove_all(dir);
    return clean ? 0 : 1;
}
