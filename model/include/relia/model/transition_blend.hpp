// SPDX-License-Identifier: Apache-2.0
// No snapping when trackers come back. When a tracker returns
// after kMinLostFrames or more, the network's output jumps, since its input
// changed, and settles over a few frames. Instead of publishing that, the
// published pose follows the network's from where it was: each frame of the
// fade it moves the eased share smoothstep(k / kBlendFrames) of the way from
// the last published pose to the network's (slerp per joint rotation, the
// root linearly), reaching it at the end. Brief drop-outs (a frame or a few,
// many a second at a high loss rate) start no fade: one started every frame
// would hold the body still. A return during a fade starts a new one from
// what was published. Allocates nothing.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/frame_model.hpp"

#include <array>
#include <cstdint>

namespace relia::model {

class TransitionBlend {
public:
    static constexpr int kBlendFrames = 12;   // 0.2 s at the model's 60 Hz
    static constexpr int kMinLostFrames = 5;  // a shorter drop-out does not start a fade

    explicit TransitionBlend(const Skeleton& skeleton = Skeleton()) : skeleton_(skeleton) {}

    void reset()
    {
        started_ = false;
        frames_into_blend_ = kBlendFrames;
        lost_for_.fill(0);
    }
    // `pose`: the network's output for a frame whose usable trackers are `usable`; replaced by what to publish.
    void apply(std::uint8_t usable, BodyPose& pose);
    bool blending() const { return frames_into_blend_ < kBlendFrames; }

private:
    Skeleton skeleton_;
    bool started_ = false;
    std::array<int, kTrackerRoleCount> lost_for_{};
    int frames_into_blend_ = kBlendFrames;
    std::array<Eigen::Quaternionf, kJointCount> previous_rotations_;  // published last frame
    Eigen::Vector3f previous_root_ = Eigen::Vector3f::Zero();
    LocalPose local_;  // scratch
    GlobalPose global_;
};

}  // namespace relia::model
