// SPDX-License-Identifier: Apache-2.0
#include "relia/core/tracker_frame.hpp"

#include <cmath>

namespace relia {

bool is_unit_quaternion(const Eigen::Quaternionf& q)
{
    const float norm = q.norm();
    return std::isfinite(norm) && std::abs(norm - 1.0f) <= kUnitQuaternionTolerance;
}

Refusal check_plausible(RigidPose& pose, float max_distance, const Eigen::Vector3f& centre)
{
    if (!pose.position.allFinite() || !pose.orientation.coeffs().allFinite()) return Refusal::NotFinite;
    if (max_distance > 0.0f && !((pose.position - centre).norm() <= max_distance)) return Refusal::TooFar;
    if (!is_unit_quaternion(pose.orientation)) return Refusal::NotARotation;
    pose.orientation.normalize();
    return Refusal::None;
}

bool make_plausible(RigidPose& pose, float max_distance)
{
    return check_plausible(pose, max_distance, Eigen::Vector3f::Zero()) == Refusal::None;
}

void RefusalCounts::add(int role, Refusal refusal)
{
    if (refusal != Refusal::None) ++counts[role][static_cast<int>(refusal) - 1];
}

void RefusalCounts::merge(const RefusalCounts& other)
{
    for (int r = 0; r < kTrackerRoleCount; ++r)
        for (int c = 0; c < kRefusalCauses; ++c) counts[r][c] += other.counts[r][c];
}

std::uint64_t RefusalCounts::total() const
{
    std::uint64_t sum = 0;
    for (const auto& role : counts)
        for (std::uint64_t n : role) sum += n;
    return sum;
}

std::string RefusalCounts::describe() const
{
    std::string text;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        for (int c = 0; c < kRefusalCauses; ++c)
            if (counts[r][c])
                text += (text.empty() ? "" : ", ") + std::string(kTrackerRoleNames[r]) + " " +
                        std::to_string(counts[r][c]) + " " + kRefusalNames[c];
    return text;
}

std::uint8_t TrackerFrame::validity_mask() const
{
    std::uint8_t mask = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (trackers[r].valid()) mask |= role_bit(r);
    return mask;
}

}  // namespace relia
