// SPDX-License-Identifier: Apache-2.0
// One frame of tracker poses, as every source delivers it and every consumer
// reads it: up to four tracker roles, each with its validity, stamped with
// CLOCK_MONOTONIC time.
#pragma once

#include "relia/core/skeleton.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace relia {

// The one plausibility rule for a tracker pose, wherever a pose enters the
// pipeline (a device parser, a driver's placement, the model's input stage):
// finite, within `max_distance` metres of its origin, and a unit quaternion
// to within kUnitQuaternionTolerance of norm 1. Fixed-point device
// quaternions round to about 1e-4; garbage (zeros, a half-written report) is
// far outside.
inline constexpr float kUnitQuaternionTolerance = 0.01f;

bool is_unit_quaternion(const Eigen::Quaternionf& q);
// True when `pose` passes the rule (distance from the origin, 0: no limit);
// its quaternion is then normalised.
bool make_plausible(RigidPose& pose, float max_distance);

// Why the rule refused a pose, for the counts people see (relia replay and
// eval, the STATUS line, relia watch).
enum class Refusal : std::uint8_t { None, NotFinite, TooFar, NotARotation };
inline constexpr int kRefusalCauses = 3;  // the causes after None
inline constexpr std::array<const char*, kRefusalCauses> kRefusalNames = {"not finite", "too far",
                                                                          "not a unit quaternion"};
// The rule with the distance measured from `centre` (a play space's), and
// why it refused; `max_distance` 0 or below: no distance limit.
Refusal check_plausible(RigidPose& pose, float max_distance, const Eigen::Vector3f& centre);

// Refused samples, by role and cause.
struct RefusalCounts {
    std::array<std::array<std::uint64_t, kRefusalCauses>, kTrackerRoleCount> counts{};

    void add(int role, Refusal refusal);  // None adds nothing
    void merge(const RefusalCounts& other);
    std::uint64_t total() const;
    // "head 120 too far, left_hand 3 not finite"; empty when none.
    std::string describe() const;
};

// The loop's and the evaluation's distance limit unless a source says
// otherwise: a sample this far from its play space's centre is garbage, not
// a person. Room-scale setups reach 10 m across (four SteamVR 2.0 base
// stations, a Quest boundary), free-roam arenas about 40 x 20 m (half of
// that across, 22 m, from their centre) and a straight run across a motion
// capture hall 17 m; 50 m passes them all and still refuses a pose in the
// wrong unit (a 1.7 m head in cm is 170 m) and uninitialised values.
inline constexpr float kDefaultMaxTrackerDistance = 50.0f;  // metres
inline constexpr float kNoDistanceLimit = 0.0f;

// Tracker masks (TrackerFrame::validity_mask, TrackerInput::valid_mask, the
// shared memory's masks): bit r stands for the tracker of role r.
inline constexpr std::uint8_t role_bit(int role) { return static_cast<std::uint8_t>(1u << role); }
inline constexpr std::uint8_t role_bit(TrackerRole role) { return role_bit(static_cast<int>(role)); }
// The three trackers every setup has, both hands, and all four roles.
inline constexpr std::array<TrackerRole, 3> kHeadAndHandRoles = {TrackerRole::Head, TrackerRole::LeftHand,
                                                                 TrackerRole::RightHand};
inline constexpr std::uint8_t kBothHands = role_bit(TrackerRole::LeftHand) | role_bit(TrackerRole::RightHand);
inline constexpr std::uint8_t kHeadAndHands = role_bit(TrackerRole::Head) | kBothHands;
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
    // Such a source's devices are each measured at their own time: role r's
    // when role_timestamp_ns[r] is set (0: timestamp_ns, as for every other source).
    std::array<std::int64_t, kTrackerRoleCount> role_timestamp_ns{};
    // Why the source refused the pose its device sent for role r (the sample
    // then not valid; None: not refused), so that reliad counts the refusal.
    std::array<Refusal, kTrackerRoleCount> refusals{};

    std::int64_t measured_ns(int role) const
    {
        return role_timestamp_ns[role] ? role_timestamp_ns[role] : timestamp_ns;
    }
    TrackerSample& operator[](TrackerRole role) { return trackers[static_cast<int>(role)]; }
    const TrackerSample& operator[](TrackerRole role) const { return trackers[static_cast<int>(role)]; }
    // Bit r set when the tracker of role r is valid.
    std::uint8_t validity_mask() const;
};

}  // namespace relia
