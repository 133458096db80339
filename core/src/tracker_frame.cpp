#include "relia/core/tracker_frame.hpp"

#include <cmath>

namespace relia {

bool is_unit_quaternion(const Eigen::Quaternionf& q)
{
    const float norm = q.norm();
    return std::isfinite(norm) && std::abs(norm - 1.0f) <= kUnitQuaternionTolerance;
}

bool make_plausible(RigidPose& pose, float max_distance)
{
    if (!pose.position.allFinite() || !(pose.position.norm() <= max_distance)) return false;
    if (!is_unit_quaternion(pose.orientation)) return false;
    pose.orientation.normalize();
    return true;
}

std::uint8_t TrackerFrame::validity_mask() const
{
    std::uint8_t mask = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (trackers[r].valid()) mask |= static_cast<std::uint8_t>(1u << r);
    return mask;
}

}  // namespace relia
