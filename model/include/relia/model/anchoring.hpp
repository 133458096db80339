// SPDX-License-Identifier: Apache-2.0
// Tracker anchoring: after the network, the published head joint and wrists
// land on their valid trackers. The network's body is right in
// shape but can be centimetres off where the user's head and hands are; a
// person in a headset sees that at once. A small analytic correction fixes
// it without touching the network or its recurrent state:
//   head: the whole body moves so that the head joint is on the head
//         tracker (leaning the spine toward it instead measured no better),
//         and the head takes the tracker's orientation;
//   hands: two-bone IK of shoulder-elbow-wrist (the elbow keeps its bend
//         plane; a target beyond the arm's reach gets the straightened arm
//         pointing at it), and the wrist takes the controller's orientation.
// When a tracker is lost or comes back the correction fades out or in over
// kBlendFrames instead of jumping. Allocates nothing; never produces NaN.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/model/tracker_input.hpp"

#include <array>
#include <cstdint>

namespace relia::model {

class Anchoring {
public:
    static constexpr int kBlendFrames = 12;  // 0.2 s at the model's 60 Hz
    static constexpr int kAnchored = 3;      // head and hands: the first three roles
    using Targets = std::array<RigidPose, kAnchored>;
    using Weights = std::array<float, kAnchored>;

    explicit Anchoring(const Skeleton& skeleton = Skeleton()) : skeleton_(skeleton) {}

    // Forget the trackers seen so far: the next valid one anchors at once.
    void reset();
    // `usable`: the roles whose poses in `input` the network used this frame.
    void apply(const TrackerInput& input, std::uint8_t usable, BodyPose& pose);

    // How much of the correction a role gets now, 0 to 1 (head, left hand, right hand).
    float weight(TrackerRole role) const { return weight_[static_cast<int>(role)]; }

    // The correction alone, with no fade of its own: each anchored joint of
    // `pose` moved `weights[r]` of the way to `targets[r]` (0: untouched).
    // The stream's output ticks use it with the newest samples.
    void place(const Targets& targets, const Weights& weights, BodyPose& pose);

private:
    void anchor_head(const RigidPose& target, float weight);
    void anchor_hand(TrackerRole hand, const RigidPose& target, float weight);
    void forward() { skeleton_.forward(local_, global_); }

    Skeleton skeleton_;
    bool started_ = false;
    Weights weight_{};
    Targets target_{};  // the last valid pose, for fading out
    LocalPose local_;   // scratch
    GlobalPose global_;
};

}  // namespace relia::model
