// SPDX-License-Identifier: Apache-2.0
#include "relia/model/features.hpp"

#include "relia/core/rotations.hpp"
#include "relia/core/tracker_frame.hpp"

#include <cmath>

namespace relia::model {

CanonicalFrame CanonicalFrame::from_head(const RigidPose& head)
{
    // The face looks along the head's +z; when it points nearly straight up
    // or down its horizontal part vanishes and the head's +y (then pointing
    // forward or back) gives the heading instead.
    Eigen::Vector3f forward = head.orientation * Eigen::Vector3f::UnitZ();
    if (forward.x() * forward.x() + forward.z() * forward.z() < 0.01f) {
        const Eigen::Vector3f up = head.orientation * Eigen::Vector3f::UnitY();
        forward = forward.y() > 0.0f ? Eigen::Vector3f(-up) : up;
    }
    CanonicalFrame frame;
    frame.yaw = std::atan2(forward.x(), forward.z());
    frame.origin = Eigen::Vector3f(head.position.x(), 0.0f, head.position.z());
    return frame;
}

FeatureBuilder::FeatureBuilder(int trackers) : trackers_(trackers) {}

void FeatureBuilder::reset()
{
    previous_valid_ = 0;
    frame_ = CanonicalFrame{};
    has_frame_ = false;
}

std::uint8_t FeatureBuilder::push(const TrackerInput& input, float* features, CanonicalFrame& frame)
{
    constexpr int kHead = static_cast<int>(TrackerRole::Head);
    std::uint8_t usable = 0;
    for (int r = 0; r < trackers_; ++r) {
        if (input.usable(r)) usable |= role_bit(r);
    }
    if (usable & (1u << kHead)) {
        frame_ = CanonicalFrame::from_head(input.poses[kHead]);
        has_frame_ = true;
    }
    if (!has_frame_) usable = 0;
    frame = frame_;
    const Eigen::Matrix3f to_canonical = frame_.rotation().transpose();
    for (int r = 0; r < trackers_; ++r) {
        float* out = features + r * kTrackerFeatures;
        if (!(usable & role_bit(r))) {
            for (int k = 0; k < kTrackerFeatures; ++k) out[k] = 0.0f;
            features[trackers_ * kTrackerFeatures + r] = 0.0f;
            continue;
        }
        const RigidPose& pose = input.poses[r];
        const Eigen::Matrix3f world = pose.orientation.normalized().toRotationMatrix();
        const bool had_previous = (previous_valid_ >> r) & 1u;
        const Eigen::Matrix3f rotational_velocity =
            had_previous ? Eigen::Matrix3f(previous_[r].orientation.normalized().toRotationMatrix().transpose() * world)
                         : Eigen::Matrix3f::Identity();
        const Eigen::Vector3f velocity = had_previous
                                             ? Eigen::Vector3f(to_canonical * (pose.position - previous_[r].position))
                                             : Eigen::Vector3f::Zero();
        Eigen::Map<Vec6<float>> orientation(out), rotation_rate(out + 6);
        Eigen::Map<Eigen::Vector3f> position(out + 12), linear_rate(out + 15);
        orientation = sixd_from_matrix(Eigen::Matrix3f(to_canonical * world));
        rotation_rate = sixd_from_matrix(rotational_velocity);
        position = to_canonical * (pose.position - frame_.origin);
        linear_rate = velocity;
        features[trackers_ * kTrackerFeatures + r] = 1.0f;
        previous_[r] = pose;
    }
    previous_valid_ = usable;
    return usable;
}

}  // namespace relia::model
