// SPDX-License-Identifier: Apache-2.0
#include "relia/model/body_stream.hpp"

#include <algorithm>
#include <cmath>

namespace relia::model {
namespace {

// Before the first good body: identity rotations at the origin.
void set_origin(BodyPose& body)
{
    body.local_rotations.fill(Eigen::Quaternionf::Identity());
    body.global_rotations.fill(Eigen::Quaternionf::Identity());
    body.positions.fill(Eigen::Vector3f::Zero());
    body.root_translation.setZero();
}

}  // namespace

BodyStream::BodyStream(FrameModel& model, float scale, std::int64_t step_period_ns)
    : model_(model),
      scale_(scale),
      step_period_ns_(step_period_ns),
      skeleton_(scale)
{
    reset();
}

void BodyStream::reset()
{
    model_.reset();
    set_origin(stepped_);
    previous_ = stepped_;
    stepped_held_ = have_body_ = can_predict_ = false;
    step_time_ns_ = previous_step_time_ns_ = last_body_time_ns_ = 0;
    held_jumps_ = 0;
}

bool BodyStream::too_fast(const BodyPose& body, std::int64_t step_time_ns) const
{
    const double seconds =
        static_cast<double>(std::max<std::int64_t>(step_time_ns - last_body_time_ns_, step_period_ns_)) / 1e9;
    const float reach = static_cast<float>(kMaxJointSpeed * seconds);
    for (int j = 0; j < kJointCount; ++j)
        if ((body.positions[j] * scale_ - stepped_.positions[j]).norm() > reach) return true;
    return false;
}

void BodyStream::show(const BodyPose& body)
{
    stepped_.local_rotations = body.local_rotations;
    stepped_.global_rotations = body.global_rotations;
    for (int j = 0; j < kJointCount; ++j) stepped_.positions[j] = body.positions[j] * scale_;
    stepped_.root_translation = body.root_translation * scale_;
    stepped_.valid_trackers = body.valid_trackers;
}

StepOutcome BodyStream::step(const TrackerInput& input, std::int64_t step_time_ns)
{
    previous_ = stepped_;
    previous_step_time_ns_ = step_time_ns_;
    const bool previous_good = have_body_ && !stepped_held_;

    const BodyPose& body = model_.step(input);
    const bool finite = body.finite();
    StepOutcome outcome;
    outcome.model_body = &body;
    outcome.implausible = finite && have_body_ && held_jumps_ < kMaxHeldJumps && too_fast(body, step_time_ns);
    outcome.held = !finite || outcome.implausible;
    if (!outcome.held) {
        show(body);
        have_body_ = true;
        held_jumps_ = 0;
        last_body_time_ns_ = step_time_ns;
    } else {
        // The animator already guards against NaN; the output never carries it either way.
        if (outcome.implausible) ++held_jumps_;
        if (!have_body_) set_origin(stepped_);
    }
    stepped_held_ = outcome.held;
    stepped_.predicted = body.predicted;  // this step's, even when an earlier body is held
    step_time_ns_ = step_time_ns;
    can_predict_ = previous_good && !stepped_held_ && step_time_ns_ > previous_step_time_ns_;
    return outcome;
}

void BodyStream::predict(float ahead, BodyPose& out)
{
    for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Quaternionf& now = stepped_.local_rotations[j];
        const Eigen::Quaternionf motion = previous_.local_rotations[j].conjugate() * now;  // one step's
        predicted_local_.rotations[j] = (now * Eigen::Quaternionf::Identity().slerp(ahead, motion)).normalized();
    }
    const Eigen::Vector3f& root = stepped_.root_translation;
    predicted_local_.root_position = root + ahead * (root - previous_.root_translation);
    skeleton_.forward(predicted_local_, predicted_global_);
    out.local_rotations = predicted_local_.rotations;
    out.global_rotations = predicted_global_.rotations;
    out.positions = predicted_global_.positions;
    out.root_translation = predicted_local_.root_position;
    out.valid_trackers = stepped_.valid_trackers;
    out.predicted = stepped_.predicted;
}

void BodyStream::body_at(std::int64_t output_time_ns, BodyFrame& frame)
{
    frame.held = stepped_held_;
    const std::int64_t ahead_ns = output_time_ns - step_time_ns_;
    if (can_predict_ && ahead_ns > 0) {
        const double step_ns = static_cast<double>(step_time_ns_ - previous_step_time_ns_);
        predict(static_cast<float>(std::min(1.0, static_cast<double>(ahead_ns) / step_ns)), frame.body);
        frame.time_ns = output_time_ns;
    } else {
        frame.body = stepped_;
        frame.time_ns = step_time_ns_;
    }
}

}  // namespace relia::model
