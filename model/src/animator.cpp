// SPDX-License-Identifier: Apache-2.0
#include "relia/model/animator.hpp"

#include "relia/core/rotations.hpp"
#include "relia/model/tensor_names.hpp"

#include <bit>
#include <cmath>

namespace relia::model {
namespace {

namespace names = tensor_names;

const Vec6<float> kIdentity6 = (Vec6<float>() << 1, 0, 0, 0, 1, 0).finished();

}  // namespace

Result<Animator> Animator::load(const std::filesystem::path& weights_file, KernelChoice kernels)
{
    auto weights = read_weights(weights_file);
    if (!weights) return weights.error();
    return Animator(*weights, kernels);
}

Animator::Animator(const Weights& w, KernelChoice kernels)
    : config_(w.config),
      kernels_(kernels),
      features_(static_cast<int>(w.config.trackers)),
      regression_sfc_(w, names::kRegressionSfc, regression_blocks(w.config)),
      regression_gru_(w, names::kRegressionGru, static_cast<int>(w.config.trackers), kernels),
      upsample_(w, names::kUpsample, kernels),
      prediction_sfc_(w, names::kPredictionSfc, prediction_blocks(w.config)),
      prediction_gru_(w, names::kPredictionGru, 1, kernels),
      expand_(w, names::kExpand, kernels),
      joint_embedding_(layers::matrix(layers::tensor(w, names::kJointEmbedding))),
      final_norm_(w, names::join(names::kTransformer, names::kFinalNorm)),
      decoder_(w, static_cast<int>(w.config.width), static_cast<int>(w.config.token_width()), kernels)
{
    if (w.has_contact_head()) contact_head_.emplace(w, static_cast<int>(w.config.token_width()), kernels);
    const auto d = config_.width, width = config_.token_width(), t = config_.trackers;
    for (std::uint32_t l = 0; l < config_.layers; ++l)
        encoder_layers_.emplace_back(w, names::encoder_layer(names::kTransformer, l), static_cast<int>(config_.heads),
                                     kJointCount, kernels);
    input_features_.setZero(feature_count(static_cast<int>(t)));
    tracker_tokens_.setZero(t * d);
    gru_inputs_.setZero(t, d + 1);
    feedback_.setZero(kFeedbackFeatures);
    prediction_token_.setZero(d);
    regression_joint_tokens_.setZero(kJointCount * d);
    prediction_joint_tokens_.setZero(kJointCount * d);
    tokens_.setZero(kJointCount, width);
    normed_.setZero(kJointCount, width);
    reset();
}

void Animator::reset()
{
    features_.reset();
    dropout_bridge_.reset();
    transition_blend_.reset();
    anchoring_.reset();
    grounding_.reset();
    head_lost_for_ = 0;
    tracker_hidden_.setZero(config_.trackers, config_.width);
    prediction_hidden_.setZero(config_.width);
    history_ = 0;
    pose_ = rest_pose_;
}

void Animator::encode_regression(const float* features)
{
    const int d = static_cast<int>(config_.width);
    const int t = static_cast<int>(config_.trackers);
    regression_sfc_.apply(features, tracker_tokens_.data());
    for (int k = 0; k < t; ++k) {
        gru_inputs_.row(k).head(d) = tracker_tokens_.segment(k * d, d).transpose();
        gru_inputs_(k, d) = features[t * kTrackerFeatures + k];  // validity
    }
    regression_gru_.step(gru_inputs_.data(), tracker_hidden_.data(), t);  // the trackers' GRUs in one product
    upsample_.apply(tracker_hidden_.data(), regression_joint_tokens_.data());
}

void Animator::build_feedback(const CanonicalFrame& frame)
{
    feedback_.setZero();
    if (history_ == 0) return;  // y(-1) = 0 at the start, as in the paper's eq. (4)
    const Eigen::Matrix3f to_canonical = frame.rotation().transpose();
    for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Matrix3f rotation =
            j == 0 ? Eigen::Matrix3f(to_canonical * previous_rotations_[0]) : previous_rotations_[j];
        feedback_.segment<6>(FeedbackLayout::kRotations + 6 * j) = sixd_from_matrix(rotation);
        feedback_.segment<6>(FeedbackLayout::kRotationVelocities + 6 * j) =
            history_ > 1 ? sixd_from_matrix(Eigen::Matrix3f(earlier_rotations_[j].transpose() * previous_rotations_[j]))
                         : kIdentity6;
        feedback_.segment<3>(FeedbackLayout::kPositions + 3 * j) =
            to_canonical * (previous_positions_[j] - frame.origin);
        feedback_.segment<3>(FeedbackLayout::kPositionVelocities + 3 * j) =
            history_ > 1 ? Eigen::Vector3f(to_canonical * (previous_positions_[j] - earlier_positions_[j]))
                         : Eigen::Vector3f::Zero();
    }
}

void Animator::encode_prediction()
{
    prediction_sfc_.apply(feedback_.data(), prediction_token_.data());
    prediction_gru_.step(prediction_token_.data(), prediction_hidden_.data());
    expand_.apply(prediction_hidden_.data(), prediction_joint_tokens_.data());
}

void Animator::run_transformer()
{
    const int d = static_cast<int>(config_.width);
    for (int j = 0; j < kJointCount; ++j) {
        tokens_.row(j).head(d) = regression_joint_tokens_.segment(j * d, d).transpose();
        tokens_.row(j).tail(d) = prediction_joint_tokens_.segment(j * d, d).transpose();
    }
    tokens_ += joint_embedding_;
    for (layers::EncoderLayer& layer : encoder_layers_) layer.apply(tokens_);
    final_norm_.apply_rows(tokens_, normed_);
}

void Animator::decode(const CanonicalFrame& frame, int valid_trackers)
{
    decoder_.apply(normed_, decoded_);
    if (!decoded_.allFinite()) {
        // Cannot happen with finite weights and inputs; if it does, hold the
        // last pose and start the recurrence over rather than pass NaN on.
        const BodyPose held = pose_;
        reset();
        pose_ = held;
        return;
    }
    earlier_rotations_ = previous_rotations_;
    earlier_positions_ = previous_positions_;
    decode_body(decoded_, frame, skeleton_, previous_rotations_, previous_positions_, global_, pose_);
    pose_.contact_learned = learned_contact();
    if (pose_.contact_learned) pose_.contact_probability = contact_head_->apply(normed_);
    history_ = std::min(history_ + 1, 2);
    pose_.valid_trackers = valid_trackers;
    pose_.predicted = valid_trackers == 0;
}

const BodyPose& Animator::step(const TrackerInput& input)
{
    // Before the network and outside its recurrence, like the corrections after it.
    TrackerInput bridged_input = input;
    const std::uint8_t bridged = corrections_on_ ? dropout_bridge_.apply(bridged_input) : 0;
    const TrackerInput& fed = corrections_on_ ? bridged_input : input;
    CanonicalFrame frame;
    const std::uint8_t usable = features_.push(fed, input_features_.data(), frame);
    if (!features_.has_frame()) {
        // No head pose yet: nothing places the body, so the network waits
        // (its state stays as reset) and the rest pose stands at the origin.
        pose_ = rest_pose_;
        pose_.predicted = true;
        return pose_;
    }
    encode_regression(input_features_.data());
    build_feedback(frame);
    encode_prediction();
    run_transformer();
    // A bridged tracker fed the network but measured nothing: the frame counts it as lost.
    decode(frame, std::popcount(static_cast<unsigned>(usable & ~bridged)));
    // After the network and outside its recurrence: the feedback stays the network's own output.
    pose_.planted_feet = 0;  // the grounding, when on, says which feet stand
    if (corrections_on_) {
        transition_blend_.apply(usable, pose_);
        const bool head_usable = usable & role_bit(TrackerRole::Head);
        if (grounding_on_ && head_usable && head_lost_for_ >= TransitionBlend::kMinLostFrames)
            grounding_.lift_feet(pose_);
        head_lost_for_ = head_usable ? 0 : head_lost_for_ + 1;
        anchoring_.apply(fed, usable, pose_);
        if (grounding_on_) grounding_.apply(pose_, !transition_blend_.blending());
    }
    return pose_;
}

}  // namespace relia::model
