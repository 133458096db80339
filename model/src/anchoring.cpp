#include "relia/model/anchoring.hpp"

#include <algorithm>
#include <cmath>

namespace relia::model {
namespace {

constexpr float kTiny = 1e-5f;            // metres: below this a direction is undefined
constexpr float kNearlyStraight = 1e-3f;  // of the arm's length
constexpr float kHingeShare = 0.02f;      // the hinge decides the bend plane below about 1 degree of bend

struct Arm {
    int collar, shoulder, elbow, wrist;
    float flexion_side;  // the elbow's hinge axis is its -y (left) or +y (right) in SMPL's rest frame
};
constexpr Arm kLeftArm{joints::kLeftCollar, joints::kLeftShoulder, joints::kLeftElbow, joints::kLeftWrist, -1.0f};
constexpr Arm kRightArm{joints::kRightCollar, joints::kRightShoulder, joints::kRightElbow, joints::kRightWrist, 1.0f};

float clamped_acos(float cosine) { return std::acos(std::clamp(cosine, -1.0f, 1.0f)); }
float smoothstep(float x) { return x * x * (3.0f - 2.0f * x); }

}  // namespace

void Anchoring::reset()
{
    started_ = false;
    weight_.fill(0.0f);
}

void Anchoring::apply(const TrackerInput& input, std::uint8_t usable, BodyPose& pose)
{
    bool any = false;
    for (int r = 0; r < kAnchored; ++r) {
        const bool valid = (usable >> r) & 1u;
        if (valid) target_[r] = input.poses[r];
        const float step = (valid ? 1.0f : -1.0f) / static_cast<float>(kBlendFrames);
        weight_[r] = started_ ? std::clamp(weight_[r] + step, 0.0f, 1.0f) : (valid ? 1.0f : 0.0f);
        any = any || weight_[r] > 0.0f;
    }
    started_ = true;
    if (!any) return;
    // Eased, so that the fade starts and ends without a kick.
    std::array<float, kAnchored> eased;
    for (int r = 0; r < kAnchored; ++r) eased[r] = smoothstep(weight_[r]);

    local_.rotations = pose.local_rotations;
    local_.root_position = pose.root_translation;
    global_.rotations = pose.global_rotations;  // the pose's own forward kinematics
    global_.positions = pose.positions;
    constexpr int kHead = static_cast<int>(TrackerRole::Head);
    if (eased[kHead] > 0.0f) anchor_head(target_[kHead], eased[kHead]);
    for (TrackerRole hand : {TrackerRole::LeftHand, TrackerRole::RightHand}) {
        const int r = static_cast<int>(hand);
        if (eased[r] > 0.0f) anchor_hand(hand, target_[r], eased[r]);
    }
    pose.local_rotations = local_.rotations;
    pose.root_translation = local_.root_position;
    pose.positions = global_.positions;
    pose.global_rotations = global_.rotations;
}

void Anchoring::anchor_head(const RigidPose& target, float weight)
{
    // The whole body moves: the network's shape is kept, only its place corrected.
    local_.root_position += weight * (target.position - global_.positions[joints::kHead]);
    const Eigen::Quaternionf facing = global_.rotations[joints::kHead].slerp(weight, target.orientation);
    local_.rotations[joints::kHead] = (global_.rotations[joints::kNeck].conjugate() * facing).normalized();
    forward();
}

void Anchoring::anchor_hand(TrackerRole hand, const RigidPose& target, float weight)
{
    const Arm& arm = hand == TrackerRole::LeftHand ? kLeftArm : kRightArm;
    const Eigen::Vector3f shoulder = global_.positions[arm.shoulder], elbow = global_.positions[arm.elbow],
                          wrist = global_.positions[arm.wrist];
    const Eigen::Vector3f goal = wrist + weight * (target.position - wrist);
    const float upper = skeleton_.bone_offset(arm.elbow).norm(), fore = skeleton_.bone_offset(arm.wrist).norm();
    const Eigen::Vector3f to = goal - shoulder;
    Eigen::Quaternionf forearm = global_.rotations[arm.elbow];
    if (to.norm() > kTiny && upper > kTiny && fore > kTiny) {
        // The reach the arm can make: beyond it, the arm straightens toward the
        // goal, short of quite straight (0.5 mm), where the elbow's angle
        // would turn float rounding into visible turns.
        const float reach =
            std::clamp(to.norm(), std::abs(upper - fore) + kTiny, (upper + fore) * (1.0f - kNearlyStraight));
        const Eigen::Vector3f to_shoulder = shoulder - elbow, to_wrist = wrist - elbow;
        const float bend_now = std::atan2(to_shoulder.cross(to_wrist).norm(), to_shoulder.dot(to_wrist));
        const float bend_wanted = clamped_acos((upper * upper + fore * fore - reach * reach) / (2.0f * upper * fore));
        // The bend plane is the arm's own; as the arm nears straight (where
        // that plane is rounding noise) the elbow's hinge axis takes over.
        const Eigen::Vector3f hinge = global_.rotations[arm.elbow] * Eigen::Vector3f(0.0f, arm.flexion_side, 0.0f);
        Eigen::Vector3f axis = (elbow - shoulder).cross(to_wrist) + kHingeShare * upper * fore * hinge;
        if (axis.norm() < kTiny * upper * fore) axis = hinge;  // bent backwards by just that much
        const Eigen::Quaternionf bend(Eigen::AngleAxisf(bend_now - bend_wanted, axis.normalized()));
        const Eigen::Vector3f bent_wrist = elbow + bend * (wrist - elbow);
        const Eigen::Quaternionf aim = Eigen::Quaternionf::FromTwoVectors(bent_wrist - shoulder, to);
        const Eigen::Quaternionf upper_arm = (aim * global_.rotations[arm.shoulder]).normalized();
        forearm = (aim * bend * forearm).normalized();
        local_.rotations[arm.shoulder] = (global_.rotations[arm.collar].conjugate() * upper_arm).normalized();
        local_.rotations[arm.elbow] = (upper_arm.conjugate() * forearm).normalized();
    }
    // The wrist as the arm now carries it, turned toward the controller.
    const Eigen::Quaternionf facing = (forearm * local_.rotations[arm.wrist]).slerp(weight, target.orientation);
    local_.rotations[arm.wrist] = (forearm.conjugate() * facing).normalized();
    forward();
}

}  // namespace relia::model
