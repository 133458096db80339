// SPDX-License-Identifier: Apache-2.0
// Brief drop-outs bridged by prediction. A tracker that misses a
// frame or a few (a radio packet lost, a controller occluded for a moment)
// has not gone anywhere: it is where its last measured pose, carried on by
// its last velocity, says, as a VR runtime predicts poses. For up to
// kMaxBridgedFrames the lost tracker's predicted pose stands in, marked
// valid, for the network and the anchoring; a longer loss is left to the
// network, which was trained for it. The velocity (linear and angular, per
// frame) is the step between the last two measured poses, over however many
// frames lay between them. Constant velocity measured better than a decaying
// one: the network, fed a body that slows, carries on a slowing body once
// the bridge ends. When the tracker is measured again, the prediction's error
// is eased out rather than jumped: the fed pose keeps kReturnErrorKept of it
// the first frame, that share of the rest each frame after (the jerk of a
// jump is what users see as jitter). Allocates nothing; never predicts from
// a pose the plausibility rule refuses.
#pragma once

#include "relia/model/tracker_input.hpp"

#include <array>
#include <cstdint>

namespace relia::model {

class DropoutBridge {
public:
    static constexpr int kMaxBridgedFrames = 6;      // 0.1 s at the model's 60 Hz
    static constexpr float kReturnErrorKept = 0.5f;  // per frame, of a return's prediction error

    void reset() { tracks_.fill(Track{}); }
    // Fills the lost roles of `input` that can be bridged with their predicted
    // poses and marks them valid, and eases measured ones just back from a
    // bridge; returns the roles it predicted.
    std::uint8_t apply(TrackerInput& input);

private:
    struct Track {
        RigidPose last;                                      // the last measured pose
        Eigen::Vector3f velocity = Eigen::Vector3f::Zero();  // metres per frame, world
        Eigen::Vector3f spin = Eigen::Vector3f::Zero();      // world angle-axis per frame
        int frames_since = -1;                               // since `last` was measured; -1: never
        // What is fed minus what was measured or predicted, fading to nothing.
        Eigen::Vector3f position_error = Eigen::Vector3f::Zero();
        Eigen::Quaternionf turn_error = Eigen::Quaternionf::Identity();

        // Measured now after the bridge predicted the frame before.
        bool back_from_bridge() const { return frames_since >= 2 && frames_since <= kMaxBridgedFrames + 1; }
        RigidPose predicted() const;             // `last` carried on for frames_since frames
        RigidPose eased(const RigidPose& pose);  // `pose` with the error left, which then fades
    };
    std::array<Track, kTrackerRoleCount> tracks_{};
};

}  // namespace relia::model
