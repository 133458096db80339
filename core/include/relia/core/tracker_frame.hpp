// One frame of tracker poses, as every source delivers it and every consumer
// reads it: up to four tracker roles, each with its validity, stamped with
// CLOCK_MONOTONIC time.
#pragma once

#include "relia/core/skeleton.hpp"

#include <array>
#include <cstdint>

namespace relia {

// The one plausibility rule for a tracker pose, wherever a pose enters the
// pipeline (a device parser, a driver's placement, the model's input stage):
// finite, within `max_distance` metres of its origin, and a unit quaternion
// to within kUnitQuaternionTolerance of norm 1. Fixed-point device
// quaternions round to about 1e-4; garbage (zeros, a half-written report) is
// far outside.
inline constexpr float kUnitQuaternionTolerance = 0.01f;

bool is_unit_quaternion(const Eigen::Quaternionf& q);
// True when `pose` passes the rule; its quaternion is then normalised.
bool make_plausible(RigidPose& pose, float max_distance);

// Tracker masks (TrackerFrame::validity_mask, TrackerInput::valid_mask, the
// shared memory's masks): bit r stands for the tracker of role r.
inline constexpr std::uint8_t role_bit(int role) { return static_cast<std::uint8_t>(1u << role); }
inline constexpr std::uint8_t role_bit(TrackerRole role) { return role_bit(static_cast<int>(role)); }
// The three trackers every setup has, and all four roles.
inline constexpr std::array<TrackerRole, 3> kHeadAndHandRoles = {TrackerRole::Head, TrackerRole::LeftHand,
                                                                 TrackerRole::RightHand};
inline constexpr std::uint8_t kHeadAndHands =
    role_bit(TrackerRole::Head) | role_bit(TrackerRole::LeftHand) | role_bit(TrackerRole::RightHand);
inline constexpr std::uint8_t kAllRoles = kHeadAndHands | role_bit(TrackerRole::Pelvis);

// Bits of TrackerSample::flags. Valid means a measured value this tick; a
// sample without it must not be used by anyone downstream, whatever its pose.
// The remaining bits are reserved for later flags (predicted, weak signal...).
enum TrackerFlag : std::uint32_t {
    kTrackerValid = 1u << 0,
};

struct TrackerSample {
    RigidPose pose;
    std::uint32_t flags = 0;

    bool valid() const { return (flags & kTrackerValid) != 0; }
};

struct TrackerFrame {
    std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC, when the poses were measured
    std::uint64_t sequence = 0;     // frame counter of the source
    std::array<TrackerSample, kTrackerRoleCount> trackers{};
    // The roles this frame measured anew. A source of several devices that
    // report one at a time (the runtime's headset and controllers) clears the
    // others' bits, so that a silent device's last sample keeps its own age.
    std::uint8_t updated_mask = kAllRoles;

    TrackerSample& operator[](TrackerRole role) { return trackers[static_cast<int>(role)]; }
    const TrackerSample& operator[](TrackerRole role) const { return trackers[static_cast<int>(role)]; }
    // Bit r set when the tracker of role r is valid.
    std::uint8_t validity_mask() const;
};

}  // namespace relia
