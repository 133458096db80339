// SPDX-License-Identifier: Apache-2.0
// Grounding: after the network and the anchoring, the feet stand on the floor.
// The anchoring moves the whole body onto the head tracker, so a network body
// a little taller than the user's stance (a crouch, a lunge, another studio's
// performer) pushes its feet through the floor, and a network foot slides
// while the real one stands. Per foot, with the pelvis and the upper body
// left where the anchoring put them:
//   never through the floor: the foot joint (the ball of the foot) stays at
//     least kToeClearance above the floor and the ankle kAnkleClearance (the
//     mean shape's flat foot has them 3 and 8.6 cm up); a lower foot is
//     raised by two-bone IK of hip-knee-ankle, so a pelvis too low for
//     straight legs bends the knees in their hinge plane (a crouch);
//   contact, with hysteresis: a foot whose ball is under kContactHeight above
//     the floor and slower than kContactSpeed plants (unless the caller says
//     not now); it lifts once higher than kLiftHeight or faster than
//     kLiftSpeed, once the network's foot is kMaxDrift away from the planted
//     spot, once the leg cannot reach it, or when the caller lifts it
//     (lift_feet). Where the pose carries a learned contact probability
//     (BodyPose::contact_learned, the network's contact head), that decides
//     instead: a foot plants above kPlantProbability, or above
//     kLiftProbability if its ball is also low and slow as above (a standing
//     foot whose probability hovers between the two), in either case only if
//     its ball is under kLiftHeight; it lifts below kLiftProbability, and the
//     drift, the reach and the caller still lift it;
//   locking: a planted foot's ball stands still on the planted spot, which is
//     the mean of where the network put the ball over the stance so far: the
//     first frame's guess is as noisy as any, and freezing it measured worse
//     (relia eval, Bandai standard: 2.27 against 2.06 cm unlocked; the mean
//     2.02). The foot keeps the network's orientation, so a heel coming off
//     the floor pivots about the ball. When it lifts, the difference from the
//     network's foot fades out over kReleaseFrames, eased, instead of jumping.
// The foot's own orientation is the network's throughout. Allocates nothing;
// deterministic; never produces NaN from finite input.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/frame_model.hpp"

#include <array>

namespace relia::model {

class Grounding {
public:
    // Heights above the floor, for the mean shape (scaled with the skeleton).
    static constexpr float kToeClearance = 0.02f;    // m; a foot joint 1 cm below its flat-foot height is allowed
    static constexpr float kAnkleClearance = 0.05f;  // m; a heel strike lowers the ankle to about 6 cm
    static constexpr float kContactHeight = 0.05f;   // m, the foot joint: the usual foot-contact rule
    static constexpr float kLiftHeight = 0.08f;      // m: the hysteresis above kContactHeight
    static constexpr float kContactSpeed = 0.25f;    // m/s, horizontal
    static constexpr float kLiftSpeed = 0.6f;        // m/s: the hysteresis above kContactSpeed
    static constexpr float kMaxDrift = 0.15f;        // m, horizontal
    static constexpr int kReleaseFrames = 12;        // 0.2 s at the model's 60 Hz
    // Learned contact: a foot plants above kPlantProbability (or above
    // kLiftProbability while low and slow) and lifts below kLiftProbability
    // (chosen on Bandai and cmu-pfnn, docs/results.md: lower thresholds plant
    // more, and cost MPJPE on other studios' capture).
    static constexpr float kPlantProbability = 0.9f;
    static constexpr float kLiftProbability = 0.6f;
    static constexpr float kFrameRate = kModelFrameRate;

    explicit Grounding(const Skeleton& skeleton = Skeleton()) : skeleton_(skeleton) {}

    // The floor's height in the trackers' frame (y up): 0 in recordings and
    // in a stage space; in reliad, `floor_height` in the configuration.
    void set_floor(float height) { floor_ = height; }
    float floor() const { return floor_; }
    // Forget the feet: no foot is planted and none is fading.
    void reset();
    // `may_plant` false: no foot plants this frame (the animator passes it
    // while the body eases back to returned trackers, model/transition_blend.hpp:
    // a foot planted in the middle of that move stops short of where it goes).
    void apply(BodyPose& pose, bool may_plant = true);
    // The body is about to move to where the trackers put it again (the head
    // is back after a loss): a planted foot would hold the legs against that
    // move until it could not reach, then lift with a jolt; lifted now, it
    // fades to the network's foot together with the body's own return.
    // `pose`: this frame's, before apply().
    void lift_feet(const BodyPose& pose);

    enum class Side { Left = 0, Right = 1 };
    bool planted(Side side) const { return feet_[static_cast<int>(side)].planted; }

private:
    struct Foot {
        bool planted = false;
        bool seen = false;                                         // `previous` holds last frame's foot
        Eigen::Vector3f plant = Eigen::Vector3f::Zero();           // where the ball stands
        int stance_frames = 0;                                     // frames planted, for the mean
        Eigen::Vector3f previous = Eigen::Vector3f::Zero();        // last frame's unlocked ball
        Eigen::Vector3f release_offset = Eigen::Vector3f::Zero();  // locked minus the network's, at the lift
        int frames_since_release = kReleaseFrames;
    };

    // Where the foot's ball goes this frame, and its planted state updated.
    // `contact_probability`: the foot's learned one, or null (thresholds decide).
    Eigen::Vector3f place_ball(Foot& foot, const Eigen::Vector3f& network_ball, bool may_plant,
                               const float* contact_probability);
    void lift(Foot& foot, const Eigen::Vector3f& network_ball);

    Skeleton skeleton_;
    float floor_ = 0.0f;
    std::array<Foot, 2> feet_{};
    LocalPose local_;  // scratch
    GlobalPose global_;
};

}  // namespace relia::model
