#include "relia/model/dropout_bridge.hpp"

#include <Eigen/Geometry>

namespace relia::model {
namespace {

// A velocity measured across a gap longer than this says little about the motion now.
constexpr int kMaxVelocityGap = DropoutBridge::kMaxBridgedFrames + 1;

// The rotation of `spin` (angle-axis) as a quaternion.
Eigen::Quaternionf turned_by(const Eigen::Vector3f& spin)
{
    const float angle = spin.norm();
    if (angle < 1e-9f) return Eigen::Quaternionf::Identity();
    return Eigen::Quaternionf(Eigen::AngleAxisf(angle, spin / angle));
}

}  // namespace

std::uint8_t DropoutBridge::apply(TrackerInput& input)
{
    std::uint8_t bridged = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        Track& track = tracks_[r];
        if (track.frames_since >= 0) ++track.frames_since;
        if (input.usable(r)) {
            const RigidPose& now = input.poses[r];
            const Eigen::Quaternionf orientation = now.orientation.normalized();
            if (track.frames_since > 0 && track.frames_since <= kMaxVelocityGap) {
                const float frames = static_cast<float>(track.frames_since);
                track.velocity = (now.position - track.last.position) / frames;
                // Eigen takes the shorter way round (an angle of at most pi).
                const Eigen::AngleAxisf turn(orientation * track.last.orientation.conjugate());
                track.spin = turn.axis() * (turn.angle() / frames);
            } else {
                track.velocity.setZero();
                track.spin.setZero();
            }
            track.last = {now.position, orientation};
            track.frames_since = 0;
            continue;
        }
        if (track.frames_since < 1 || track.frames_since > kMaxBridgedFrames) continue;
        const float carried = static_cast<float>(track.frames_since);  // frames at the last velocity
        input.poses[r].position = track.last.position + carried * track.velocity;
        input.poses[r].orientation = (turned_by(carried * track.spin) * track.last.orientation).normalized();
        input.valid_mask |= role_bit(r);
        bridged |= role_bit(r);
    }
    return bridged;
}

}  // namespace relia::model
