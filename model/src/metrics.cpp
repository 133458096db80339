#include "relia/model/metrics.hpp"

#include "relia/model/rotations.hpp"

#include <numbers>

namespace relia::model {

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
    return sum / kJointCount * 180.0 / std::numbers::pi;
}

double mpjve_cm_s(const JointPositions& predicted, const JointPositions& predicted_before, const JointPositions& truth,
                  const JointPositions& truth_before, double frame_rate)
{
    double sum = 0.0;
    for (int j = 0; j < kJointCount; ++j)
        sum += ((predicted[j] - predicted_before[j]) - (truth[j] - truth_before[j])).cast<double>().norm();
    return 100.0 * frame_rate * sum / kJointCount;
}

void ErrorTotals::add(const JointPositions& predicted, const JointRotations& predicted_local,
                      const JointPositions& truth, const JointRotations& truth_local)
{
    position_sum_ += model::mpjpe_cm(predicted, truth);
    rotation_sum_ += model::mpjre_deg(predicted_local, truth_local);
    ++frames_;
    if (has_previous_) {
        velocity_sum_ += model::mpjve_cm_s(predicted, previous_predicted_, truth, previous_truth_, frame_rate_);
        ++velocity_frames_;
    }
    previous_predicted_ = predicted;
    previous_truth_ = truth;
    has_previous_ = true;
}

}  // namespace relia::model
