// The standard pose-error metrics, one definition for the trainer's
// validation, the tests and the evaluation.
//
// MPJPE: mean per-joint position error, cm. MPJRE: mean per-joint rotation
// error of the local rotations, degrees, geodesic (the angle of R_pred^-1
// R_true, not the axis-angle component difference of older code). MPJVE: mean
// per-joint velocity error, cm/s, by finite differences times the frame rate.
#pragma once

#include "relia/model/skeleton.hpp"

#include <array>

namespace relia::model {

using JointPositions = std::array<Eigen::Vector3f, kJointCount>;
using JointRotations = std::array<Eigen::Quaternionf, kJointCount>;

double mpjpe_cm(const JointPositions& predicted, const JointPositions& truth);
double mpjre_deg(const JointRotations& predicted, const JointRotations& truth);
double mpjve_cm_s(const JointPositions& predicted, const JointPositions& predicted_before,
                  const JointPositions& truth, const JointPositions& truth_before, double frame_rate);

// Running means over a stream of frames; MPJVE counts from the second frame.
class ErrorTotals {
public:
    explicit ErrorTotals(double frame_rate) : frame_rate_(frame_rate) {}
    void add(const JointPositions& predicted, const JointRotations& predicted_local, const JointPositions& truth,
             const JointRotations& truth_local);
    void restart_sequence() { has_previous_ = false; }  // next frame starts a new recording

    double mpjpe_cm() const { return frames_ ? position_sum_ / frames_ : 0.0; }
    double mpjre_deg() const { return frames_ ? rotation_sum_ / frames_ : 0.0; }
    double mpjve_cm_s() const { return velocity_frames_ ? velocity_sum_ / velocity_frames_ : 0.0; }
    long frames() const { return frames_; }

private:
    double frame_rate_;
    double position_sum_ = 0.0, rotation_sum_ = 0.0, velocity_sum_ = 0.0;
    long frames_ = 0, velocity_frames_ = 0;
    bool has_previous_ = false;
    JointPositions previous_predicted_{}, previous_truth_{};
};

}  // namespace relia::model
