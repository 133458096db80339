// SPDX-License-Identifier: Apache-2.0
// The procedural body VR users run today, from the same trackers: a
// VRIK-style solver as FinalIK's and VRChat's public documentation describe
// it (written here from that description; no code copied). It is the
// baseline the network is measured against (`relia eval --models ik`), and a
// real-time stage like the others: it allocates nothing, and reliad could run it.
//   the body's heading: the head's, turned toward the hands' when both are
//     seen (half of the difference, up to kMaxHandsTurn);
//   the torso: the pelvis turned to that heading, the turn from it to the
//     head spread over spine1, spine2, spine3, the neck and the head (their
//     shares sum to one, so the head ends with the tracker's orientation), and
//     the whole body moved so that the head joint is on the tracker: a lower
//     head lowers the pelvis, and the legs bend;
//   the arms: two-bone IK from the shoulder to each hand tracker, the elbow
//     bending in its hinge plane (VRIK's bend goal: down and back), the wrist
//     turned to the tracker; a hand never seen hangs at the side, a lost one
//     stays where it was last seen;
//   the feet: planted until the body has moved or turned past a step
//     threshold (kStepDistance from where the foot should stand, kStepTurn
//     from the heading, or both in part);
//     then the foot farther from its place steps, over kStepSeconds, along an
//     arc kStepHeight high, to where the body will stand (its place, plus the
//     body's velocity over the rest of the step and kLookAhead more), and the other
//     follows unless it already stands near its place; one foot at a time;
//     the knees bend by two-bone IK of hip-knee-ankle, the hips coming down
//     where a leg would have to stretch; the feet lie flat, each keeping its
//     heading while planted and turning to the body's over its step.
//   the user's size: as VRIK's calibration scales the avatar to the player,
//     the body grows to the highest head seen (the mean shape at least, 1.3x
//     at most): a user standing up straight once fits it.
// The step threshold and the look-ahead were chosen on the Bandai test set's
// standard scenario (docs/results.md): 0.12 m and half a step.
// With the head lost, the body is held (predicted).
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/model/tracker_input.hpp"

#include <array>

namespace relia::model {

class ProceduralBody final : public FrameModel {
public:
    static constexpr float kFrameRate = kModelFrameRate;  // one step() a frame
    static constexpr float kStepDistance = 0.12f;         // m from the foot's place before it steps
    static constexpr float kStepTurn = 0.52f;             // rad (30 degrees) between a foot's heading and the body's
    static constexpr float kStepSeconds = 0.30f;          // one step
    static constexpr float kStepHeight = 0.07f;           // m: the arc's top above the floor
    static constexpr float kMaxHandsTurn = 0.6f;          // rad the hands may turn the heading from the head's
    static constexpr float kVelocitySmoothing = 0.15f;    // per frame, for the body's velocity
    static constexpr float kLookAhead = 0.5f;             // steps ahead along the body's motion a foot should stand
    static constexpr std::array<float, 5> kSpineShares = {0.15f, 0.15f, 0.15f, 0.25f, 0.30f};  // spine1 .. head

    explicit ProceduralBody(float floor_height = 0.0f);
    const BodyPose& step(const TrackerInput& input) override;
    void reset() override;

private:
    struct Foot {
        Eigen::Vector3f plant = Eigen::Vector3f::Zero();  // where it stands (y: the floor)
        Eigen::Vector3f from = Eigen::Vector3f::Zero();   // while stepping: where the step began
        float yaw = 0.0f, from_yaw = 0.0f;                // its heading; while stepping, the one it began with
        float progress = 1.0f;                            // of the step under way; 1: planted
    };

    void fit_height(float head_y);
    float ankle_height() const;  // the rest pose's ankle joint above the floor
    float heading(const TrackerInput& input) const;
    void place_torso(const RigidPose& head, float yaw);
    void place_feet(float yaw);
    void reach_hand(int side);
    void finish(int valid_trackers, bool predicted);

    Skeleton skeleton_;
    float floor_;
    LocalPose local_;
    GlobalPose global_;
    BodyPose pose_;
    std::array<RigidPose, 2> hands_{};  // last seen
    std::array<bool, 2> hand_seen_{};
    std::array<Foot, 2> feet_{};
    bool started_ = false;
    Eigen::Vector3f last_root_ = Eigen::Vector3f::Zero();
    Eigen::Vector3f velocity_ = Eigen::Vector3f::Zero();  // horizontal, m/s
    int last_stepped_ = 1;
    int follow_ = -1;  // the foot that may follow the step just landed; -1: none
};

}  // namespace relia::model
