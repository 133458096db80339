// SPDX-License-Identifier: Apache-2.0
// End-to-end latency of reliad: from a tracker sample's timestamp to the
// frame being readable in another process, and the loop's jitter, as
// percentiles. Runs the real reliad with the shipped model and the replay
// driver (the bundled recording, looping) and reads it like a consumer.
//
//   relia_latency_bench [--frames 10000] [--rate 60] [--output-rate HZ] [--realtime]
// --output-rate publishes at a headset's rate (e.g. 90) while the model steps
// at --rate: frames between steps are predicted to their own tick's time, so
// besides sample -> readable it reports tick (the time the pose is for) -> readable.
#include "child_process.hpp"
#include "relia/relia_client.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

struct Percentiles {
    double p50, p99, max;
};

Percentiles percentiles(std::vector<double> values)
{
    std::sort(values.begin(), values.end());
    const auto at = [&](double q) {
        return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))];
    };
    return {at(0.50), at(0.99), values.back()};
}

void print(const char* what, const std::vector<double>& values)
{
    const Percentiles p = percentiles(values);
    std::printf("%-44s p50 %7.3f ms   p99 %7.3f ms   max %7.3f ms\n", what, p.p50, p.p99, p.max);
}

}  // namespace

int main(int argc, char** argv)
{
    long frames = 10000;
    double rate = 60, output_rate = 0;
    bool realtime = false;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--frames" && i + 1 < argc)
            frames = std::atol(argv[++i]);
        else if (arg == "--rate" && i + 1 < argc)
            rate = std::atof(argv[++i]);
        else if (arg == "--output-rate" && i + 1 < argc)
            output_rate = std::atof(argv[++i]);
        else if (arg == "--realtime")
            realtime = true;
        else {
            std::fprintf(stderr,
                         "usage: relia_latency_bench [--frames N] [--rate HZ] [--output-rate HZ] [--realtime]\n");
            return 2;
        }
    }
    const std::string name = "relia-bench-" + std::to_string(getpid());
    const std::filesystem::path config = std::filesystem::temp_directory_path() / (name + ".toml");
    const double published_rate = output_rate > 0 ? output_rate : rate;
    std::ofstream(config) << "frame_rate = " << rate << "\noutput_rate = " << published_rate << "\n[output]\nname = \""
                          << name << "\"\n[realtime]\nenabled = " << (realtime ? "true" : "false")
                          << "\n[sources.replay]\ndriver = \"replay\"\n[roles.head]\nsource = \"replay\"\n"
                             "[roles.left_hand]\nsource = \"replay\"\n[roles.right_hand]\nsource = \"replay\"\n";
    relia::test::ChildProcess daemon({RELIAD_PATH, "--config", config.string()});

    relia_client client;
    relia_open(&client, name.c_str());
    std::vector<double> end_to_end, tick_to_readable, sample_to_publish, tick_to_publish, interval_error;
    std::uint64_t last = 0, missed = 0;
    std::int64_t last_publish = 0;
    const double period_ms = 1000.0 / published_rate;
    relia_frame frame;
    const std::int64_t give_up =
        relia_now_ns() + static_cast<std::int64_t>((static_cast<double>(frames) / published_rate + 30) * 1e9);
    std::printf(
        "reliad stepping at %.0f Hz, publishing at %.0f Hz (realtime %s), reading %ld frames (about %.0f s)...\n", rate,
        published_rate, realtime ? "on" : "off", frames, static_cast<double>(frames) / published_rate);
    std::fflush(stdout);
    while (static_cast<long>(end_to_end.size()) < frames && relia_now_ns() < give_up) {
        // A consumer polling every 50 us: that is the resolution of the end-to-end figure.
        if (relia_read_latest(&client, &frame) == RELIA_OK && frame.frame_number != last) {
            const std::int64_t now = relia_now_ns();
            if (last != 0) {  // the first frame seen may be old
                missed += frame.frame_number - last - 1;
                end_to_end.push_back(static_cast<double>(now - frame.sample_time_ns) / 1e6);
                tick_to_readable.push_back(static_cast<double>(now - frame.tick_time_ns) / 1e6);
                sample_to_publish.push_back(static_cast<double>(frame.publish_time_ns - frame.sample_time_ns) / 1e6);
                tick_to_publish.push_back(static_cast<double>(frame.publish_time_ns - frame.tick_time_ns) / 1e6);
                if (frame.frame_number == last + 1)
                    interval_error.push_back(
                        std::abs(static_cast<double>(frame.publish_time_ns - last_publish) / 1e6 - period_ms));
            }
            last = frame.frame_number;
            last_publish = frame.publish_time_ns;
        }
        usleep(50);
    }
    const std::uint64_t overruns = client.header ? client.header->overruns : 0;
    relia_close(&client);
    daemon.signal(SIGTERM);
    daemon.wait(std::chrono::seconds(5));
    std::filesystem::remove(config);
    if (end_to_end.empty()) {
        std::fprintf(stderr, "no frames read: is reliad working? (run it by hand with this config)\n");
        return 1;
    }
    std::printf("%zu frames, %llu not seen by the reader, %llu overruns\n", end_to_end.size(),
                static_cast<unsigned long long>(missed), static_cast<unsigned long long>(overruns));
    print("sample -> readable in another process", end_to_end);
    print("pose time (tick) -> readable", tick_to_readable);
    print("sample -> published", sample_to_publish);
    print("tick deadline -> published (wake + step)", tick_to_publish);
    print("loop jitter |publish interval - period|", interval_error);
    return 0;
}
