// SPDX-License-Identifier: Apache-2.0
// The one data path from tracker samples to the animator's input, shared by
// reliad's loop, `relia eval` and `relia replay --animate`, so that an
// evaluation streams exactly what the daemon would feed:
//   joint = sample (world, base x sensor already applied by the driver)
//           x the role's device-to-joint offset,
//   then the one plausibility rule (core/tracker_frame.hpp), then the
//   model's body size: positions divided by user height / mean-shape height.
// A role is valid only when its sample is valid, configured and plausible.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/core/tracker_frame.hpp"

#include <array>
#include <cstdint>

namespace relia::model {

// What the animator consumes each tick: up to four tracker poses (world
// frame, model body size) with bit r of valid_mask set when the tracker of
// role r measured.
struct TrackerInput {
    std::array<RigidPose, kTrackerRoleCount> poses{};
    std::uint8_t valid_mask = 0;

    bool valid(int role) const { return (valid_mask >> role) & 1u; }
    // Valid and fit to use: finite, with a unit quaternion (core/tracker_frame.hpp).
    bool usable(int role) const;
};

// How far from its source's play-space centre a role's joint may be.
struct DistanceLimit {
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // world frame
    float max_distance = kDefaultMaxTrackerDistance;   // metres; 0: no limit
};

struct InputCalibration {
    // joint = device * offset, per role (a controller's origin is not the wrist).
    std::array<RigidPose, kTrackerRoleCount> offsets{};
    std::uint8_t configured_mask = kAllRoles;  // roles some source feeds
    std::array<DistanceLimit, kTrackerRoleCount> limits{};
    float height = Skeleton::kMeanShapeHeight;  // the user's, metres

    // The same limit for every role.
    void limit_all(const DistanceLimit& limit) { limits.fill(limit); }

    float scale() const { return height / Skeleton::kMeanShapeHeight; }
};

struct PlacedTrackers {
    std::array<RigidPose, kTrackerRoleCount> joints{};  // world, user size; valid roles only
    std::uint8_t rejected_mask = 0;                     // valid samples the plausibility rule refused
    std::array<Refusal, kTrackerRoleCount> refusals{};  // and why, per role (None where not refused)
};

class InputStage {
public:
    explicit InputStage(const InputCalibration& calibration = {}) : calibration_(calibration) {}

    // Fills `input` (model size) and `placed` (world, user size) from one
    // sample per role; allocates nothing.
    void apply(const std::array<TrackerSample, kTrackerRoleCount>& samples, TrackerInput& input,
               PlacedTrackers& placed) const;
    // One frame's input; the refusals counted into `refusals` when given.
    TrackerInput apply(const TrackerFrame& frame, RefusalCounts* refusals = nullptr) const;

    const InputCalibration& calibration() const { return calibration_; }

private:
    InputCalibration calibration_;
};

}  // namespace relia::model
