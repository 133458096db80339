// SPDX-License-Identifier: Apache-2.0
#include "two_bone_ik.hpp"

#include <algorithm>
#include <cmath>

namespace relia::model {
namespace {

constexpr float kTiny = 1e-5f;            // metres: below this a direction is undefined
constexpr float kNearlyStraight = 1e-3f;  // of the limb's length
constexpr float kHingeShare = 0.02f;      // the hinge decides the bend plane below about 1 degree of bend
constexpr int kHingeIterations = 4;       // a turn about a hinge tilted off the limb's plane, refined

float clamped_acos(float cosine) { return std::acos(std::clamp(cosine, -1.0f, 1.0f)); }

}  // namespace

LimbReach reach(const Limb& limb, const Skeleton& skeleton, const Eigen::Vector3f& goal, const GlobalPose& global,
                LocalPose& local)
{
    const Eigen::Vector3f root = global.positions[limb.root], middle = global.positions[limb.middle],
                          end = global.positions[limb.end];
    const float upper = skeleton.bone_offset(limb.middle).norm(), lower = skeleton.bone_offset(limb.end).norm();
    const Eigen::Vector3f to = goal - root;
    LimbReach result{global.rotations[limb.middle], true};
    if (to.norm() <= kTiny || upper <= kTiny || lower <= kTiny) return result;
    const float longest = (upper + lower) * (1.0f - kNearlyStraight);
    result.reached = to.norm() <= longest;
    const float distance = std::clamp(to.norm(), std::abs(upper - lower) + kTiny, longest);
    const Eigen::Vector3f to_root = root - middle, to_end = end - middle;
    const float bend_now = std::atan2(to_root.cross(to_end).norm(), to_root.dot(to_end));
    const float bend_wanted =
        clamped_acos((upper * upper + lower * lower - distance * distance) / (2.0f * upper * lower));
    const Eigen::Vector3f hinge =
        global.rotations[limb.middle] * Eigen::Vector3f(limb.hinge_x, limb.hinge_y, limb.hinge_z);
    Eigen::Quaternionf bend;
    if (limb.hinge_only) {
        // The interior angle changes about as fast as the turn about the hinge
        // (the cosine of the hinge's tilt off the limb's plane), so a few
        // steps of the difference settle it.
        float turn = 0.0f;
        for (int i = 0; i < kHingeIterations; ++i) {
            const Eigen::Vector3f bent = Eigen::AngleAxisf(turn, hinge) * to_end;
            turn += std::atan2(to_root.cross(bent).norm(), to_root.dot(bent)) - bend_wanted;
        }
        bend = Eigen::AngleAxisf(turn, hinge);
    } else {
        Eigen::Vector3f axis = (middle - root).cross(to_end) + kHingeShare * upper * lower * hinge;
        if (axis.norm() < kTiny * upper * lower) axis = hinge;  // bent backwards by just that much
        bend = Eigen::AngleAxisf(bend_now - bend_wanted, axis.normalized());
    }
    const Eigen::Vector3f bent_end = middle + bend * (end - middle);
    const Eigen::Quaternionf aim = Eigen::Quaternionf::FromTwoVectors(bent_end - root, to);
    const Eigen::Quaternionf upper_rotation = (aim * global.rotations[limb.root]).normalized();
    result.middle_rotation = (aim * bend * global.rotations[limb.middle]).normalized();
    local.rotations[limb.root] = (global.rotations[limb.parent].conjugate() * upper_rotation).normalized();
    local.rotations[limb.middle] = (upper_rotation.conjugate() * result.middle_rotation).normalized();
    return result;
}

}  // namespace relia::model
