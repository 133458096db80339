// SPDX-License-Identifier: Apache-2.0
#include "relia/eval/metrics.hpp"

#include "relia/core/rotations.hpp"

#include <algorithm>
#include <numbers>

namespace relia::eval {

double mpjpe_cm(const JointPositions& predicted, const JointPositions& truth)
{
    double sum = 0.0;
    for (int j = 0; j < kJointCount; ++j) sum += (predicted[j] - truth[j]).cast<double>().norm();
    return 100.0 * sum / kJointCount;
}

double mpjre_deg(const JointRotations& predicted, const JointRotations& truth)
{
    double sum = 0.0;
    for (int j = 0; j < kJointCount; ++j)
        sum += rotation_angle_between(predicted[j].cast<double>(), truth[j].cast<double>());
    return sum / kJointCount * kDegreesPerRadian;
}

double mpjve_cm_s(const JointPositions& predicted, const JointPositions& predicted_before, const JointPositions& truth,
                  const JointPositions& truth_before, double frame_rate)
{
    double sum = 0.0;
    for (int j = 0; j < kJointCount; ++j)
        sum += ((predicted[j] - predicted_before[j]) - (truth[j] - truth_before[j])).cast<double>().norm();
    return 100.0 * frame_rate * sum / kJointCount;
}

double position_error_cm(const JointPositions& predicted, const JointPositions& truth, std::span<const int> joints)
{
    double sum = 0.0;
    for (int j : joints) sum += (predicted[j] - truth[j]).cast<double>().norm();
    return 100.0 * sum / static_cast<double>(joints.size());
}

Jerk jerk(const std::array<const JointPositions*, 4>& f, double frame_rate)
{
    Jerk out;
    const double scale = frame_rate * frame_rate * frame_rate;
    for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Vector3d third = (*f[3])[j].cast<double>() - 3.0 * (*f[2])[j].cast<double>() +
                                      3.0 * (*f[1])[j].cast<double>() - (*f[0])[j].cast<double>();
        const double magnitude = third.norm() * scale;
        out.mean += magnitude / kJointCount;
        out.peak = std::max(out.peak, magnitude);
    }
    return out;
}

void ErrorTotals::add(const JointPositions& predicted, const JointRotations& predicted_local,
                      const JointPositions& truth, const JointRotations& truth_local)
{
    position_sum_ += eval::mpjpe_cm(predicted, truth);
    rotation_sum_ += eval::mpjre_deg(predicted_local, truth_local);
    hand_sum_ += position_error_cm(predicted, truth, kHandJoints);
    upper_sum_ += position_error_cm(predicted, truth, kUpperBodyJoints);
    lower_sum_ += position_error_cm(predicted, truth, kLowerBodyJoints);
    ++frames_;
    if (history_ >= 1) {
        velocity_sum_ += eval::mpjve_cm_s(predicted, previous_predicted_[0], truth, previous_truth_[0], frame_rate_);
        ++velocity_frames_;
    }
    last_peak_jerk_ = last_truth_peak_jerk_ = 0.0;
    if (history_ >= 3) {
        const Jerk mine =
            jerk({&previous_predicted_[2], &previous_predicted_[1], &previous_predicted_[0], &predicted}, frame_rate_);
        const Jerk theirs = jerk({&previous_truth_[2], &previous_truth_[1], &previous_truth_[0], &truth}, frame_rate_);
        jerk_sum_ += mine.mean;
        truth_jerk_sum_ += theirs.mean;
        last_peak_jerk_ = mine.peak;
        last_truth_peak_jerk_ = theirs.peak;
        ++jerk_frames_;
    }
    previous_predicted_[2] = previous_predicted_[1];
    previous_predicted_[1] = previous_predicted_[0];
    previous_predicted_[0] = predicted;
    previous_truth_[2] = previous_truth_[1];
    previous_truth_[1] = previous_truth_[0];
    previous_truth_[0] = truth;
    history_ = std::min(history_ + 1, 3);
}

namespace {

constexpr std::array<int, 2> kFootJoints = {joints::kLeftFoot, joints::kRightFoot};
constexpr std::array<int, 4> kFloorJoints = {joints::kLeftAnkle, joints::kRightAnkle, joints::kLeftFoot,
                                             joints::kRightFoot};

// How far the lowest foot joint is under the floor (0 when none is).
double depth_below_floor(const JointPositions& body)
{
    double lowest = 0.0;
    for (int j : kFloorJoints) lowest = std::min(lowest, static_cast<double>(body[j].y()));
    return -lowest;
}

double horizontal_speed(const Eigen::Vector3f& now, const Eigen::Vector3f& before, double frame_rate)
{
    return frame_rate * Eigen::Vector2d(now.x() - before.x(), now.z() - before.z()).norm();
}

}  // namespace

void GroundTotals::add(const JointPositions& predicted, const JointPositions& truth)
{
    ++frames_;
    if (const double depth = depth_below_floor(predicted); depth > kPenetrationDepth) {
        ++below_;
        depth_sum_ += depth;
    }
    if (depth_below_floor(truth) > kPenetrationDepth) ++truth_below_;
    if (have_previous_) {
        for (int side = 0; side < 2; ++side) {
            const int j = kFootJoints[side];
            const auto in_contact = [&](const Eigen::Vector3f& now, const Eigen::Vector3f& before) {
                return now.y() < kContactHeight && frame_rate_ * (now - before).norm() < kContactSpeed;
            };
            const bool truth_contact = in_contact(truth[j], previous_truth_[side]);
            const bool predicted_contact = in_contact(predicted[j], previous_[side]);
            predicted_contacts_ += predicted_contact;
            if (predicted_contact) planted_slide_sum_ += horizontal_speed(predicted[j], previous_[side], frame_rate_);
            if (!truth_contact) continue;
            ++truth_contacts_;
            both_contacts_ += predicted_contact;
            floating_ += predicted[j].y() > kContactHeight;
            skate_sum_ += horizontal_speed(predicted[j], previous_[side], frame_rate_);
            truth_skate_sum_ += horizontal_speed(truth[j], previous_truth_[side], frame_rate_);
        }
    }
    for (int side = 0; side < 2; ++side) {
        previous_[side] = predicted[kFootJoints[side]];
        previous_truth_[side] = truth[kFootJoints[side]];
    }
    have_previous_ = true;
}

double GroundTotals::contact_f1() const
{
    const long labelled = truth_contacts_ + predicted_contacts_;
    return labelled ? 2.0 * static_cast<double>(both_contacts_) / static_cast<double>(labelled) : 0.0;
}

void GroundTotals::merge(const GroundTotals& o)
{
    frames_ += o.frames_;
    below_ += o.below_;
    truth_below_ += o.truth_below_;
    depth_sum_ += o.depth_sum_;
    truth_contacts_ += o.truth_contacts_;
    predicted_contacts_ += o.predicted_contacts_;
    both_contacts_ += o.both_contacts_;
    floating_ += o.floating_;
    skate_sum_ += o.skate_sum_;
    truth_skate_sum_ += o.truth_skate_sum_;
    planted_slide_sum_ += o.planted_slide_sum_;
}

void ErrorTotals::merge(const ErrorTotals& o)
{
    position_sum_ += o.position_sum_;
    rotation_sum_ += o.rotation_sum_;
    velocity_sum_ += o.velocity_sum_;
    jerk_sum_ += o.jerk_sum_;
    truth_jerk_sum_ += o.truth_jerk_sum_;
    hand_sum_ += o.hand_sum_;
    upper_sum_ += o.upper_sum_;
    lower_sum_ += o.lower_sum_;
    frames_ += o.frames_;
    velocity_frames_ += o.velocity_frames_;
    jerk_frames_ += o.jerk_frames_;
}

}  // namespace relia::eval
