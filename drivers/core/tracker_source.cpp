#include "relia/drivers/tracker_source.hpp"

#include <ctime>

namespace relia::drivers {

std::uint8_t TrackerFrame::validity_mask() const
{
    std::uint8_t mask = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (trackers[r].valid()) mask |= static_cast<std::uint8_t>(1u << r);
    return mask;
}

model::TrackerInput TrackerFrame::model_input() const
{
    model::TrackerInput input;
    for (int r = 0; r < kTrackerRoleCount; ++r) input.poses[r] = trackers[r].pose;
    input.valid_mask = validity_mask();
    return input;
}

std::string_view device_state_name(DeviceState state)
{
    switch (state) {
    case DeviceState::Connected: return "connected";
    case DeviceState::Lost: return "lost";
    case DeviceState::Error: return "error";
    case DeviceState::Finished: return "finished";
    }
    return "unknown";
}

std::int64_t monotonic_now_ns()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace relia::drivers
