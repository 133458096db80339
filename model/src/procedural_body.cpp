// SPDX-License-Identifier: Apache-2.0
#include "relia/model/procedural_body.hpp"

#include "easing.hpp"
#include "relia/model/features.hpp"
#include "two_bone_ik.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>

namespace relia::model {
namespace {

constexpr int kHeadRole = static_cast<int>(TrackerRole::Head);
constexpr std::array<int, 2> kHandRoles = {static_cast<int>(TrackerRole::LeftHand),
                                           static_cast<int>(TrackerRole::RightHand)};
constexpr std::array<int, 5> kSpineChain = {joints::kSpine1, joints::kSpine2, joints::kSpine3, joints::kNeck,
                                            joints::kHead};
constexpr std::array<int, 2> kAnkles = {joints::kLeftAnkle, joints::kRightAnkle};
constexpr std::array<int, 2> kShoulders = {joints::kLeftShoulder, joints::kRightShoulder};
constexpr float kPi = std::numbers::pi_v<float>;
// An arm never seen hangs this far down from the T-pose (about its shoulder's z).
constexpr float kHangingArm = 1.35f;  // rad
// The other foot follows a step once it is this share of kStepDistance from its place.
constexpr float kFollowShare = 0.25f;
// The mean shape's head joint above the floor, standing in the rest pose.
const float kRestHeadHeight = Skeleton().rest_pelvis_height() + Skeleton().rest_joints()[joints::kHead].y();
// The body grows to a head seen this much higher than its own, up to kMaxScale.
constexpr float kRefit = 0.002f, kMaxScale = 1.3f;
// A leg reaches this share of its length at most: reach() stops short of
// quite straight (0.1 %), and a goal at that length is reached exactly.
constexpr float kStraightShare = 0.998f;

float wrapped(float angle) { return std::remainder(angle, 2.0f * kPi); }

Eigen::Quaternionf about_y(float yaw) { return Eigen::Quaternionf(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY())); }

}  // namespace

ProceduralBody::ProceduralBody(float floor_height) : floor_(floor_height) { reset(); }

void ProceduralBody::reset()
{
    local_ = LocalPose::rest();
    skeleton_.forward(local_, global_);
    pose_ = BodyPose::rest();
    skeleton_ = Skeleton();
    hand_seen_ = {};
    feet_ = {};
    started_ = false;
    velocity_ = Eigen::Vector3f::Zero();
    last_stepped_ = 1;
    follow_ = -1;
}

void ProceduralBody::fit_height(float head_y)
{
    // The body of a user whose head stands that high; never smaller than the mean shape.
    const float scale = (head_y - floor_) / kRestHeadHeight;
    if (scale <= skeleton_.scale() * (1.0f + kRefit) || scale > kMaxScale) return;
    skeleton_ = Skeleton(scale);
}

float ProceduralBody::ankle_height() const
{
    return skeleton_.rest_pelvis_height() + skeleton_.rest_joints()[joints::kLeftAnkle].y();
}

float ProceduralBody::heading(const TrackerInput& input) const
{
    const float head_yaw = CanonicalFrame::from_head(input.poses[kHeadRole]).yaw;
    if (!input.usable(kHandRoles[0]) || !input.usable(kHandRoles[1])) return head_yaw;
    // Facing +z, the left hand is on +x: forward is (left - right) x up.
    const Eigen::Vector3f across = input.poses[kHandRoles[0]].position - input.poses[kHandRoles[1]].position;
    const Eigen::Vector3f forward = across.cross(Eigen::Vector3f::UnitY());
    if (forward.squaredNorm() < 1e-4f) return head_yaw;  // hands one above the other
    const float turn = wrapped(std::atan2(forward.x(), forward.z()) - head_yaw);
    if (std::abs(turn) > kPi / 2) return head_yaw;  // arms crossed: the hands say nothing of the heading
    return head_yaw + std::clamp(0.5f * turn, -kMaxHandsTurn, kMaxHandsTurn);
}

void ProceduralBody::place_torso(const RigidPose& head, float yaw)
{
    local_ = LocalPose::rest();
    const Eigen::Quaternionf body = about_y(yaw);
    local_.rotations[joints::kPelvis] = body;
    // The head's turn from the heading, a share to each joint of the chain; the
    // shares are powers of one rotation, so they compose to exactly that turn.
    const Eigen::Quaternionf bend = (body.conjugate() * head.orientation).normalized();
    for (std::size_t i = 0; i < kSpineChain.size(); ++i)
        local_.rotations[kSpineChain[i]] = Eigen::Quaternionf::Identity().slerp(kSpineShares[i], bend);
    for (int side = 0; side < 2; ++side)
        local_.rotations[kShoulders[side]] =
            Eigen::Quaternionf(Eigen::AngleAxisf(side == 0 ? -kHangingArm : kHangingArm, Eigen::Vector3f::UnitZ()));
    skeleton_.forward(local_, global_);
    local_.root_position = head.position - global_.positions[joints::kHead];  // the head joint on the tracker
    skeleton_.forward(local_, global_);
}

void ProceduralBody::place_feet(float yaw)
{
    const Eigen::Quaternionf body = about_y(yaw);
    std::array<Eigen::Vector3f, 2> home;
    for (int side = 0; side < 2; ++side) {
        Eigen::Vector3f rest = skeleton_.rest_joints()[kAnkles[side]];
        rest.y() = 0.0f;
        home[side] = local_.root_position + body * rest;
        home[side].y() = floor_;
    }
    const Eigen::Vector3f root(local_.root_position.x(), 0.0f, local_.root_position.z());
    if (!started_) {
        for (int side = 0; side < 2; ++side) {
            feet_[side].plant = home[side];
            feet_[side].yaw = yaw;
        }
        last_root_ = root;
        started_ = true;
    }
    velocity_ += kVelocitySmoothing * ((root - last_root_) * kFrameRate - velocity_);
    last_root_ = root;
    const float threshold = kStepDistance * skeleton_.scale();
    const auto start_step = [&](int side) {
        feet_[side].from = feet_[side].plant;
        feet_[side].from_yaw = feet_[side].yaw;
        feet_[side].progress = 0.0f;
    };
    // Where each foot should stand: its place a step ahead along the body's
    // motion, so that a walking body is over the foot while the other steps
    // (and a foot that has just landed ahead of it is where it should be).
    std::array<Eigen::Vector3f, 2> ahead;
    for (int side = 0; side < 2; ++side) ahead[side] = home[side] + velocity_ * (kLookAhead * kStepSeconds);
    const bool stepping = feet_[0].progress < 1.0f || feet_[1].progress < 1.0f;
    if (!stepping) {
        // How far each foot is from where it should stand, and how far turned
        // from the heading, as shares of the thresholds at which it steps.
        std::array<float, 2> need;
        for (int side = 0; side < 2; ++side)
            need[side] = horizontal_distance(feet_[side].plant, ahead[side]) / threshold +
                         std::abs(wrapped(yaw - feet_[side].yaw)) / kStepTurn;
        // The other foot follows a step unless it already stands about where it should.
        if (follow_ >= 0 && need[follow_] > kFollowShare) {
            start_step(follow_);
        } else if (std::max(need[0], need[1]) > 1.0f) {
            // The foot farther from its place; about as far: the one that did not step last.
            const int side = std::abs(need[0] - need[1]) < 0.1f ? 1 - last_stepped_ : (need[1] > need[0]);
            start_step(side);
        }
        follow_ = -1;
    }
    std::array<Eigen::Vector3f, 2> ankle_goals;
    for (int side = 0; side < 2; ++side) {
        Foot& foot = feet_[side];
        float lift = 0.0f;
        if (foot.progress < 1.0f) {
            foot.progress = std::min(1.0f, foot.progress + 1.0f / (kStepSeconds * kFrameRate));
            // Where it should stand when the step lands.
            const Eigen::Vector3f target = ahead[side] + velocity_ * (kStepSeconds * (1.0f - foot.progress));
            foot.plant = foot.from + smoothstep(foot.progress) * (target - foot.from);
            foot.plant.y() = floor_;
            foot.yaw = foot.from_yaw + smoothstep(foot.progress) * wrapped(yaw - foot.from_yaw);
            lift = kStepHeight * skeleton_.scale() * std::sin(kPi * foot.progress);
            if (foot.progress >= 1.0f) {
                last_stepped_ = side;
                follow_ = 1 - side;  // considered next frame: never both feet in the air
            }
        }
        ankle_goals[side] = Eigen::Vector3f(foot.plant.x(), floor_ + ankle_height() + lift, foot.plant.z());
    }
    // A planted foot never slides: where a leg would have to stretch past its
    // length, the hips come down to it (the head then a little under its
    // tracker: 0.9 cm on average on the Bandai test set).
    float drop = 0.0f;
    for (int side = 0; side < 2; ++side) {
        const Limb& leg = kLegs[side];
        const float length =
            kStraightShare * (skeleton_.bone_offset(leg.middle).norm() + skeleton_.bone_offset(leg.end).norm());
        const Eigen::Vector3f to_hip = global_.positions[leg.root] - ankle_goals[side];
        const float across = Eigen::Vector2f(to_hip.x(), to_hip.z()).squaredNorm();
        drop = std::max(drop, to_hip.y() - std::sqrt(std::max(length * length - across, 0.0f)));
    }
    if (drop > 0.0f) {
        local_.root_position.y() -= drop;
        skeleton_.forward(local_, global_);
    }
    for (int side = 0; side < 2; ++side) {
        const LimbReach leg = reach(kLegs[side], skeleton_, ankle_goals[side], global_, local_);
        local_.rotations[kAnkles[side]] = (leg.middle_rotation.conjugate() * about_y(feet_[side].yaw)).normalized();
        skeleton_.forward(local_, global_);
    }
}

void ProceduralBody::reach_hand(int side)
{
    if (!hand_seen_[side]) return;  // hangs at the side
    const Limb& arm = side == 0 ? kLeftArm : kRightArm;
    const RigidPose& target = hands_[side];
    const Eigen::Quaternionf forearm = reach(arm, skeleton_, target.position, global_, local_).middle_rotation;
    local_.rotations[arm.end] = (forearm.conjugate() * target.orientation).normalized();
    skeleton_.forward(local_, global_);
}

void ProceduralBody::finish(int valid_trackers, bool predicted)
{
    pose_.local_rotations = local_.rotations;
    pose_.root_translation = local_.root_position;
    pose_.positions = global_.positions;
    pose_.global_rotations = global_.rotations;
    pose_.valid_trackers = valid_trackers;
    pose_.predicted = predicted;
    pose_.planted_feet =
        (feet_[0].progress >= 1.0f ? kLeftFootPlanted : 0) | (feet_[1].progress >= 1.0f ? kRightFootPlanted : 0);
}

const BodyPose& ProceduralBody::step(const TrackerInput& input)
{
    const int valid = std::popcount(static_cast<unsigned>(input.valid_mask));
    if (!input.usable(kHeadRole)) {  // held where it was
        pose_.valid_trackers = valid;
        pose_.predicted = true;
        return pose_;
    }
    for (int side = 0; side < 2; ++side) {
        if (!input.usable(kHandRoles[side])) continue;
        hands_[side] = input.poses[kHandRoles[side]];
        hand_seen_[side] = true;
    }
    fit_height(input.poses[kHeadRole].position.y());
    const float yaw = heading(input);
    place_torso(input.poses[kHeadRole], yaw);
    place_feet(yaw);
    for (int side = 0; side < 2; ++side) reach_hand(side);
    finish(valid, false);
    return pose_;
}

}  // namespace relia::model
