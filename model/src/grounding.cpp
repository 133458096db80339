// SPDX-License-Identifier: Apache-2.0
#include "relia/model/grounding.hpp"

#include "easing.hpp"
#include "two_bone_ik.hpp"

#include <algorithm>
#include <limits>

namespace relia::model {
namespace {

constexpr std::array<int, 2> kBalls = {joints::kLeftFoot, joints::kRightFoot};  // SMPL's foot joint
constexpr float kUnmoved = 1e-6f;  // metres: an ankle this close to its goal is left alone

}  // namespace

void Grounding::reset() { feet_ = {}; }

void Grounding::lift(Foot& foot, const Eigen::Vector3f& network_ball)
{
    foot.planted = false;
    foot.release_offset = foot.plant - network_ball;
    foot.frames_since_release = 0;
}

Eigen::Vector3f Grounding::place_ball(Foot& foot, const Eigen::Vector3f& network_ball, bool may_plant,
                                      const float* contact_probability)
{
    const float scale = skeleton_.scale();
    // Unlocked, the ball follows the network's, plus what is left of the fade after a lift.
    if (foot.frames_since_release < kReleaseFrames) ++foot.frames_since_release;
    const float fading = 1.0f - smoothstep(static_cast<float>(foot.frames_since_release) / kReleaseFrames);
    Eigen::Vector3f free = network_ball + fading * foot.release_offset;
    free.y() = std::max(free.y(), floor_ + kToeClearance * scale);
    const float height = free.y() - floor_;
    const float speed =
        foot.seen ? kFrameRate * horizontal_distance(free, foot.previous) : std::numeric_limits<float>::infinity();
    foot.previous = free;
    foot.seen = true;
    // Learned, the foot stands by its probability (what the network's foot
    // does cannot say so on motion whose legs it gets out of phase), or, where
    // the probability is only middling, if the network's foot is low and slow
    // too; otherwise by the network's foot's height and speed alone.
    const bool low_and_slow = height < kContactHeight * scale && speed < kContactSpeed;
    const bool stands = contact_probability ? *contact_probability > kPlantProbability ||
                                                  (low_and_slow && *contact_probability > kLiftProbability)
                                            : low_and_slow;
    const bool leaves = contact_probability ? *contact_probability < kLiftProbability
                                            : height > kLiftHeight * scale || speed > kLiftSpeed;
    if (foot.planted) {
        // On the frame it lifts the ball still stands where it was; the fade starts with the next.
        if (leaves || horizontal_distance(foot.plant, free) > kMaxDrift * scale) {
            lift(foot, network_ball);
        } else {
            ++foot.stance_frames;
            foot.plant += (free - foot.plant) / static_cast<float>(foot.stance_frames);
        }
        return foot.plant;
    }
    if (may_plant && stands && height < kLiftHeight * scale) {
        foot.planted = true;
        foot.plant = free;
        foot.stance_frames = 1;
    }
    return free;
}

void Grounding::lift_feet(const BodyPose& pose)
{
    for (int side = 0; side < 2; ++side)
        if (feet_[side].planted) lift(feet_[side], pose.positions[kBalls[side]]);
}

void Grounding::apply(BodyPose& pose, bool may_plant)
{
    local_.rotations = pose.local_rotations;
    local_.root_position = pose.root_translation;
    global_.rotations = pose.global_rotations;  // the pose's own forward kinematics
    global_.positions = pose.positions;
    const float ankle_floor = floor_ + kAnkleClearance * skeleton_.scale();
    bool moved = false;
    for (int side = 0; side < 2; ++side) {
        const Limb& leg = kLegs[side];
        Foot& foot = feet_[side];
        const Eigen::Vector3f network_ball = pose.positions[kBalls[side]];
        const Eigen::Quaternionf foot_rotation = pose.global_rotations[leg.end];  // the network's, kept
        Eigen::Vector3f ankle_goal = place_ball(foot, network_ball, may_plant,
                                                pose.contact_learned ? &pose.contact_probability[side] : nullptr) -
                                     foot_rotation * skeleton_.bone_offset(kBalls[side]);
        ankle_goal.y() = std::max(ankle_goal.y(), ankle_floor);
        if ((ankle_goal - pose.positions[leg.end]).norm() < kUnmoved) continue;
        const LimbReach leg_reach = reach(leg, skeleton_, ankle_goal, global_, local_);
        local_.rotations[leg.end] = (leg_reach.middle_rotation.conjugate() * foot_rotation).normalized();
        moved = true;
        if (!leg_reach.reached && foot.planted) lift(foot, network_ball);
    }
    pose.planted_feet = (feet_[0].planted ? kLeftFootPlanted : 0) | (feet_[1].planted ? kRightFootPlanted : 0);
    if (!moved) return;
    skeleton_.forward(local_, global_);
    pose.local_rotations = local_.rotations;
    pose.positions = global_.positions;
    pose.global_rotations = global_.rotations;
}

}  // namespace relia::model
