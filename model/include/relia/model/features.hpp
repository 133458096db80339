// SPDX-License-Identifier: Apache-2.0
// Input features of the network, built frame by frame from tracker poses.
//
// Invariance: features are expressed in a canonical frame per frame: origin at
// the head's floor position (x, 0, z), rotated by the head's heading (yaw of
// the face's +z about +y). Per frame rather than per sequence because a user
// walks and turns for hours: a frame fixed at the start would let features
// grow without bound and depend on where the session began. The head's height
// stays as it is. While the head is lost the last canonical frame is held.
// Before the first head pose there is no frame, and no tracker is usable:
// the input never depends on where the room's origin is.
// Rotational velocities R(t-1)^-1 R(t) are frame-free; linear velocities are
// world differences turned into the current canonical frame; a tracker that
// was lost the frame before gets zero velocity (identity rotation) instead of
// a difference across the gap. A lost tracker's 18 values are all zero, as
// the paper zeroes lost trackers, and its validity input is 0.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/network_config.hpp"
#include "relia/model/tracker_input.hpp"

#include <array>
#include <cstdint>

namespace relia::model {

// A rotation about +y by `yaw` and a translation on the floor.
struct CanonicalFrame {
    float yaw = 0.0f;
    Eigen::Vector3f origin = Eigen::Vector3f::Zero();  // y = 0

    Eigen::Matrix3f rotation() const { return Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()).toRotationMatrix(); }
    static CanonicalFrame from_head(const RigidPose& head);
};

// Features per frame: per tracker [orientation 6D, rotational velocity 6D,
// position 3, linear velocity 3], then one validity value per tracker.
inline constexpr int feature_count(int trackers) { return trackers * (kTrackerFeatures + 1); }

class FeatureBuilder {
public:
    explicit FeatureBuilder(int trackers);

    // Writes feature_count(trackers) values to `features` and the canonical
    // frame they are expressed in to `frame`; returns the trackers actually
    // used: a pose marked valid but holding NaN/Inf or a quaternion the
    // plausibility rule refuses counts as lost. Allocates nothing.
    std::uint8_t push(const TrackerInput& input, float* features, CanonicalFrame& frame);
    void reset();
    // Whether a head pose has fixed a canonical frame since the reset.
    bool has_frame() const { return has_frame_; }

private:
    int trackers_;
    std::array<RigidPose, kTrackerRoleCount> previous_{};
    std::uint8_t previous_valid_ = 0;
    CanonicalFrame frame_;
    bool has_frame_ = false;
};

}  // namespace relia::model
