// SPDX-License-Identifier: Apache-2.0
#include "relia/model/body_stream.hpp"

#include "easing.hpp"

#include <algorithm>
#include <cmath>

namespace relia::model {
namespace {

constexpr float kThereMetres = 1e-5f, kThereRadians = 1e-5f;

// Before the first good body: identity rotations at the origin.
void set_origin(BodyPose& body)
{
    body.local_rotations.fill(Eigen::Quaternionf::Identity());
    body.global_rotations.fill(Eigen::Quaternionf::Identity());
    body.positions.fill(Eigen::Vector3f::Zero());
    body.root_translation.setZero();
}

}  // namespace

BodyStream::BodyStream(FrameModel& model, float scale, std::int64_t step_period_ns, std::int64_t output_period_ns)
    : model_(model),
      scale_(scale),
      step_period_ns_(step_period_ns),
      settles_(output_period_ns < step_period_ns),
      skeleton_(scale),
      anchoring_(skeleton_)
{
    reset();
}

void BodyStream::reset()
{
    model_.reset();
    set_origin(stepped_);
    previous_ = stepped_;
    step_input_ = TrackerInput{};
    stepped_held_ = have_body_ = can_predict_ = false;
    step_time_ns_ = previous_step_time_ns_ = last_body_time_ns_ = 0;
    held_jumps_ = 0;
    settle_rotations_.fill(Eigen::Quaternionf::Identity());
    settle_root_.setZero();
}

bool BodyStream::too_fast(const BodyPose& body, const TrackerInput& input, std::int64_t step_time_ns) const
{
    // A tracker that came back or was lost changes what the model knows: its body may rightly jump.
    if (input.valid_mask != step_input_.valid_mask) return false;
    float trackers_moved = 0;  // metres, user size: the play space recentred moves every joint with it
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (input.valid(r))
            trackers_moved =
                std::max(trackers_moved, scale_ * (input.poses[r].position - step_input_.poses[r].position).norm());
    const double seconds =
        static_cast<double>(std::max<std::int64_t>(step_time_ns - last_body_time_ns_, step_period_ns_)) / 1e9;
    const float reach = static_cast<float>(kMaxJointSpeed * seconds) + trackers_moved;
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
    stepped_.planted_feet = body.planted_feet;
    stepped_.contact_learned = body.contact_learned;
    stepped_.contact_probability = body.contact_probability;
}

StepOutcome BodyStream::step(const TrackerInput& input, std::int64_t step_time_ns)
{
    // Where the stream is now, before this step moves it on.
    const bool was_showing = have_body_;
    if (was_showing) local_at(step_time_ns, predicted_local_);
    settle_steps_ = settles_ && input.valid_mask == step_input_.valid_mask ? kSettleSteps : 0.0f;
    previous_ = stepped_;
    previous_step_time_ns_ = step_time_ns_;
    const bool previous_good = have_body_ && !stepped_held_;

    const BodyPose& body = model_.step(input);
    const bool finite = body.finite();
    StepOutcome outcome;
    outcome.model_body = &body;
    outcome.implausible = finite && have_body_ && held_jumps_ < kMaxHeldJumps && too_fast(body, input, step_time_ns);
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
    step_input_ = input;
    step_time_ns_ = step_time_ns;
    can_predict_ = previous_good && !stepped_held_ && step_time_ns_ > previous_step_time_ns_;

    // What is left to settle: the stream as it was, against this step.
    if (was_showing) {
        for (int j = 0; j < kJointCount; ++j)
            settle_rotations_[j] =
                (stepped_.local_rotations[j].conjugate() * predicted_local_.rotations[j]).normalized();
        settle_root_ = predicted_local_.root_position - stepped_.root_translation;
    }
    return outcome;
}

void BodyStream::local_at(std::int64_t time_ns, LocalPose& out) const
{
    const double since =
        std::max(0.0, static_cast<double>(time_ns - step_time_ns_) / static_cast<double>(step_period_ns_));
    const float ahead = static_cast<float>(std::min(1.0, since));
    const float settled = settle_steps_ > 0 ? static_cast<float>(std::min(1.0, since / settle_steps_)) : 1.0f;
    const float settle = 1.0f - smoothstep(settled);
    const float moving = can_predict_ ? ahead : 0.0f;
    for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Quaternionf& now = stepped_.local_rotations[j];
        const Eigen::Quaternionf motion = previous_.local_rotations[j].conjugate() * now;  // one step's
        out.rotations[j] = (now * Eigen::Quaternionf::Identity().slerp(moving, motion) *
                            Eigen::Quaternionf::Identity().slerp(settle, settle_rotations_[j]))
                               .normalized();
    }
    const Eigen::Vector3f& root = stepped_.root_translation;
    out.root_position = root + moving * (root - previous_.root_translation) + settle * settle_root_;
}

void BodyStream::follow_trackers(const TrackerInput& newest, BodyPose& body)
{
    Anchoring::Targets targets;
    Anchoring::Weights weights{};
    for (int r = 0; r < Anchoring::kAnchored; ++r) {
        if (!newest.usable(r) || !step_input_.valid(r)) continue;
        const RigidPose& then = step_input_.poses[r];
        const RigidPose& now = newest.poses[r];
        const int joint = kTrackerJoint[r];
        targets[r].position = stepped_.positions[joint] + scale_ * (now.position - then.position);
        targets[r].orientation =
            (now.orientation * then.orientation.conjugate() * stepped_.global_rotations[joint]).normalized();
        // Already there (a tick at the step itself): left as it is, since the arm's IK would bend a straight arm a little.
        if ((body.positions[joint] - targets[r].position).norm() < kThereMetres &&
            body.global_rotations[joint].angularDistance(targets[r].orientation) < kThereRadians)
            continue;
        weights[r] = 1.0f;
    }
    anchoring_.place(targets, weights, body);
}

void BodyStream::body_at(std::int64_t output_time_ns, BodyFrame& frame, const TrackerInput* newest)
{
    frame.held = stepped_held_;
    frame.time_ns = std::max(output_time_ns, step_time_ns_);
    if (!have_body_) {
        frame.body = stepped_;
        return;
    }
    local_at(frame.time_ns, predicted_local_);
    skeleton_.forward(predicted_local_, predicted_global_);
    BodyPose& out = frame.body;
    out.local_rotations = predicted_local_.rotations;
    out.global_rotations = predicted_global_.rotations;
    out.positions = predicted_global_.positions;
    out.root_translation = predicted_local_.root_position;
    out.valid_trackers = stepped_.valid_trackers;
    out.predicted = stepped_.predicted;
    out.planted_feet = stepped_.planted_feet;
    out.contact_learned = stepped_.contact_learned;
    out.contact_probability = stepped_.contact_probability;
    if (newest && !stepped_held_) follow_trackers(*newest, out);
}

}  // namespace relia::model
