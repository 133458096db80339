// SPDX-License-Identifier: Apache-2.0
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

RigidPose DropoutBridge::Track::predicted() const
{
    const float frames = static_cast<float>(frames_since);
    return {last.position + frames * velocity, (turned_by(frames * spin) * last.orientation).normalized()};
}

RigidPose DropoutBridge::Track::eased(const RigidPose& pose)
{
    position_error *= kReturnErrorKept;
    turn_error = Eigen::Quaternionf::Identity().slerp(kReturnErrorKept, turn_error);
    return {pose.position + position_error, (turn_error * pose.orientation).normalized()};
}

std::uint8_t DropoutBridge::apply(TrackerInput& input)
{
    std::uint8_t bridged = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        Track& track = tracks_[r];
        if (track.frames_since >= 0) ++track.frames_since;
        if (input.usable(r)) {
            const RigidPose measured{input.poses[r].position, input.poses[r].orientation.normalized()};
            if (track.back_from_bridge()) {
                const RigidPose guess = track.predicted();
                track.position_error += guess.position - measured.position;
                track.turn_error =
                    (track.turn_error * guess.orientation * measured.orientation.conjugate()).normalized();
            }
            input.poses[r] = track.eased(measured);
            if (track.frames_since > 0 && track.frames_since <= kMaxVelocityGap) {
                const float frames = static_cast<float>(track.frames_since);
                track.velocity = (measured.position - track.last.position) / frames;
                // Eigen takes the shorter way round (an angle of at most pi).
                const Eigen::AngleAxisf turn(measured.orientation * track.last.orientation.conjugate());
                track.spin = turn.axis() * (turn.angle() / frames);
            } else {
                track.velocity.setZero();
                track.spin.setZero();
            }
            track.last = measured;
            track.frames_since = 0;
            continue;
        }
        if (track.frames_since < 1 || track.frames_since > kMaxBridgedFrames) {
            track.position_error.setZero();
            track.turn_error = Eigen::Quaternionf::Identity();
            continue;
        }
        input.poses[r] = track.eased(track.predicted());
        input.valid_mask |= role_bit(r);
        bridged |= role_bit(r);
    }
    return bridged;
}

}  // namespace relia::model
