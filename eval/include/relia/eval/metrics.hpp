// SPDX-License-Identifier: Apache-2.0
// The standard pose-error metrics, one definition for the trainer's
// validation, the tests and the evaluation.
//
// MPJPE: mean per-joint position error, cm. MPJRE: mean per-joint rotation
// error of the local rotations, degrees, geodesic (the angle of R_pred^-1
// R_true, not the axis-angle component difference of older code). MPJVE: mean
// per-joint velocity error, cm/s, by finite differences times the frame rate.
// Jitter: mean per-joint jerk magnitude (third finite difference times the
// frame rate cubed), in 100 m/s^3 as AvatarPoser reports it. Hand, upper- and
// lower-body errors: MPJPE over those joints.
#pragma once

#include "relia/core/skeleton.hpp"

#include <array>
#include <span>

namespace relia::eval {

using JointPositions = std::array<Eigen::Vector3f, kJointCount>;
using JointRotations = std::array<Eigen::Quaternionf, kJointCount>;

double mpjpe_cm(const JointPositions& predicted, const JointPositions& truth);
double mpjre_deg(const JointRotations& predicted, const JointRotations& truth);
double mpjve_cm_s(const JointPositions& predicted, const JointPositions& predicted_before, const JointPositions& truth,
                  const JointPositions& truth_before, double frame_rate);

inline constexpr std::array<int, 2> kHandJoints = {20, 21};
// The pelvis counts as lower body.
inline constexpr std::array<int, 9> kLowerBodyJoints = {0, 1, 2, 4, 5, 7, 8, 10, 11};
inline constexpr std::array<int, 13> kUpperBodyJoints = {3, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21};
double position_error_cm(const JointPositions& predicted, const JointPositions& truth, std::span<const int> joints);

// Jerk from four consecutive frames, `frames[3]` the newest, in m/s^3: the
// mean over joints, and the largest.
struct Jerk {
    double mean = 0, peak = 0;
};
Jerk jerk(const std::array<const JointPositions*, 4>& frames, double frame_rate);

// Running means over a stream of frames; MPJVE counts from the second frame.
class ErrorTotals {
public:
    explicit ErrorTotals(double frame_rate) : frame_rate_(frame_rate) {}
    void add(const JointPositions& predicted, const JointRotations& predicted_local, const JointPositions& truth,
             const JointRotations& truth_local);
    void restart_sequence() { history_ = 0; }  // next frame starts a new recording

    double mpjpe_cm() const { return frames_ ? position_sum_ / frames_ : 0.0; }
    double mpjre_deg() const { return frames_ ? rotation_sum_ / frames_ : 0.0; }
    double mpjve_cm_s() const { return velocity_frames_ ? velocity_sum_ / velocity_frames_ : 0.0; }
    double jitter() const { return jerk_frames_ ? jerk_sum_ / jerk_frames_ / 100.0 : 0.0; }  // 100 m/s^3
    double truth_jitter() const { return jerk_frames_ ? truth_jerk_sum_ / jerk_frames_ / 100.0 : 0.0; }
    double hand_cm() const { return frames_ ? hand_sum_ / frames_ : 0.0; }
    double upper_body_cm() const { return frames_ ? upper_sum_ / frames_ : 0.0; }
    double lower_body_cm() const { return frames_ ? lower_sum_ / frames_ : 0.0; }
    long frames() const { return frames_; }
    // The peak joint jerk of the last frame added (m/s^3; 0 until four frames), and the truth's.
    double last_peak_jerk() const { return last_peak_jerk_; }
    double last_truth_peak_jerk() const { return last_truth_peak_jerk_; }

    // Sums of another stream (e.g. another thread's recordings) added in.
    void merge(const ErrorTotals& other);

private:
    double frame_rate_;
    double position_sum_ = 0.0, rotation_sum_ = 0.0, velocity_sum_ = 0.0, jerk_sum_ = 0.0, truth_jerk_sum_ = 0.0;
    double hand_sum_ = 0.0, upper_sum_ = 0.0, lower_sum_ = 0.0;
    double last_peak_jerk_ = 0.0, last_truth_peak_jerk_ = 0.0;
    long frames_ = 0, velocity_frames_ = 0, jerk_frames_ = 0;
    int history_ = 0;                                                        // frames of this sequence so far, up to 3
    std::array<JointPositions, 3> previous_predicted_{}, previous_truth_{};  // newest first
};

// The feet and the floor (y = 0), per side (the ankle and the foot joint,
// SMPL's 7/10 and 8/11). The contact rule is the usual one of foot-skating
// metrics: a foot is in contact while its foot joint (the ball of the foot)
// is less than kContactHeight above the floor and moves slower than
// kContactSpeed. Both the body and the truth are labelled by it.
//   below the floor: frames in which a foot joint is more than
//     kPenetrationDepth under it, and the mean depth of the deepest one;
//   skating: the horizontal speed of the body's foot while the truth's is in contact;
//   contact F1: the body's contacts against the truth's, over feet and frames;
//   floating: the share of the truth's contacts in which the body's foot is
//     more than kContactHeight above the floor.
class GroundTotals {
public:
    static constexpr double kContactHeight = 0.05;     // m
    static constexpr double kContactSpeed = 0.25;      // m/s
    static constexpr double kPenetrationDepth = 0.01;  // m

    explicit GroundTotals(double frame_rate) : frame_rate_(frame_rate) {}
    void add(const JointPositions& predicted, const JointPositions& truth);
    void restart_sequence() { have_previous_ = false; }
    void merge(const GroundTotals& other);

    double below_floor_share() const { return frames_ ? static_cast<double>(below_) / frames_ : 0.0; }
    double truth_below_floor_share() const { return frames_ ? static_cast<double>(truth_below_) / frames_ : 0.0; }
    double below_floor_depth_cm() const { return below_ ? 100.0 * depth_sum_ / below_ : 0.0; }
    double skating_cm_s() const { return truth_contacts_ ? 100.0 * skate_sum_ / truth_contacts_ : 0.0; }
    double truth_skating_cm_s() const { return truth_contacts_ ? 100.0 * truth_skate_sum_ / truth_contacts_ : 0.0; }
    // Sliding while planted: a foot's horizontal speed while that foot is itself
    // in contact by the same rule (the slide a user sees), the body's over its
    // own contacts and the truth's over the truth's.
    double planted_sliding_cm_s() const
    {
        return predicted_contacts_ ? 100.0 * planted_slide_sum_ / predicted_contacts_ : 0.0;
    }
    double truth_planted_sliding_cm_s() const { return truth_skating_cm_s(); }
    double contact_f1() const;
    double floating_share() const { return truth_contacts_ ? static_cast<double>(floating_) / truth_contacts_ : 0.0; }
    long frames() const { return frames_; }

private:
    double frame_rate_;
    bool have_previous_ = false;
    std::array<Eigen::Vector3f, 2> previous_{}, previous_truth_{};  // the foot joints
    long frames_ = 0, below_ = 0, truth_below_ = 0;
    double depth_sum_ = 0.0;
    long truth_contacts_ = 0, predicted_contacts_ = 0, both_contacts_ = 0, floating_ = 0;
    double skate_sum_ = 0.0, truth_skate_sum_ = 0.0, planted_slide_sum_ = 0.0;
};

}  // namespace relia::eval
