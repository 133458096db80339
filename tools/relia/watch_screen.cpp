// SPDX-License-Identifier: Apache-2.0
#include "watch_screen.hpp"

#include "relia/core/skeleton.hpp"
#include "relia/core/tracker_frame.hpp"

#include <algorithm>
#include <cstdio>

namespace relia::cli {
namespace {

const char* source_state_name(std::uint32_t state)
{
    switch (state) {
        case RELIA_SOURCE_CONNECTED: return "connected";
        case RELIA_SOURCE_LOST: return "LOST";
        case RELIA_SOURCE_ERROR: return "ERROR";
        case RELIA_SOURCE_FINISHED: return "finished";
        default: return "?";
    }
}

// One line per tracker source: its state and what it says.
std::string describe_sources(relia_client& client)
{
    std::string out;
    relia_source_status status;
    for (std::uint32_t i = 0; relia_read_source(&client, i, &status) == RELIA_OK; ++i) {
        char line[400];
        std::snprintf(line, sizeof line, "source %-10s %-9s %.*s\n", status.name, source_state_name(status.state), 100,
                      status.message);
        out += line;
    }
    return out;
}

std::string describe(const relia_frame& frame, const relia_header& header, double rate, double latency_ms)
{
    char line[256];
    std::string out;
    std::snprintf(line, sizeof line, "reliad pid %d  epoch %016llx  %.0f Hz  overruns %llu\n", header.publisher_pid,
                  static_cast<unsigned long long>(header.epoch), header.frame_rate,
                  static_cast<unsigned long long>(header.overruns));
    out += line;
    std::snprintf(line, sizeof line,
                  "frame %-9llu rate %5.1f Hz  latency %5.2f ms (sample to read)  %5.2f ms (tick to publish)\n",
                  static_cast<unsigned long long>(frame.frame_number), rate, latency_ms,
                  static_cast<double>(frame.publish_time_ns - frame.tick_time_ns) / 1e6);
    out += line;
    out += "trackers:";
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        const bool configured = header.configured_mask & role_bit(r);
        const bool valid = frame.validity_mask & role_bit(r);
        out += "  " + std::string(kTrackerRoleNames[r]) + (configured ? (valid ? " ok" : " LOST") : " -");
    }
    std::snprintf(line, sizeof line, "   confidence %.2f%s%s\n", frame.confidence,
                  (frame.flags & RELIA_FRAME_PREDICTED) ? "  PREDICTED" : "",
                  (frame.flags & RELIA_FRAME_HELD) ? "  HELD" : "");
    out += line;
    out += "joint              x       y       z\n";
    for (const char* joint : {"head", "left_wrist", "right_wrist", "pelvis", "left_ankle", "right_ankle"}) {
        const int j = *joint_index(joint);
        std::snprintf(line, sizeof line, "%-13s %7.3f %7.3f %7.3f\n", joint, frame.positions[j][0],
                      frame.positions[j][1], frame.positions[j][2]);
        out += line;
    }
    return out;
}

// One line per output besides the segment (VMC, VRChat, SolarXR): its state and counts.
std::string describe_outputs(relia_client& client)
{
    std::string out;
    relia_source_status status;
    for (std::uint32_t i = 0; relia_read_output(&client, i, &status) == RELIA_OK; ++i) {
        char line[400];
        std::snprintf(line, sizeof line, "output %-9s %-9s %.*s\n", status.name,
                      status.state == RELIA_SOURCE_CONNECTED ? "sending" : "waiting", 120, status.message);
        out += line;
    }
    return out;
}

// The samples reliad refused, by role and cause, with a warning; nothing when none.
std::string describe_refusals(relia_client& client)
{
    std::uint64_t refused[RELIA_TRACKER_COUNT][RELIA_REFUSAL_CAUSES];
    if (relia_read_refusals(&client, refused) != RELIA_OK) return {};
    RefusalCounts counts;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        std::copy(refused[r], refused[r] + kRefusalCauses, counts.counts[r].begin());
    if (counts.total() == 0) return {};
    return "WARNING: samples refused: " + counts.describe() +
           " (too far: beyond max_tracker_distance of its play space)\n";
}

// The calibration in use (or the last one refused), in one line; nothing from an older reliad.
std::string describe_calibration(relia_client& client)
{
    relia_source_status status;
    if (relia_read_calibration(&client, &status) != RELIA_OK) return {};
    static constexpr const char* kStates[] = {"none", "measuring", "in use", "refused"};
    const char* state = status.state < std::size(kStates) ? kStates[status.state] : "unknown";
    char line[400];
    std::snprintf(line, sizeof line, "calibration %-9s %.*s\n", state, 200, status.message);
    return line;
}

}  // namespace

std::string watch_screen(relia_client& client, const relia_frame& frame, double rate, double latency_ms)
{
    // A snapshot first: reading the sources may find the daemon gone and detach.
    const relia_header header = *client.header;
    std::string screen = describe(frame, header, rate, latency_ms);
    screen += describe_sources(client);
    screen += describe_outputs(client);
    screen += describe_calibration(client);
    screen += describe_refusals(client);
    return screen;
}

}  // namespace relia::cli
