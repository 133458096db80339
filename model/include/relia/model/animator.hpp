// SPDX-License-Identifier: Apache-2.0
// The embedded animator: the ReliaAvatar network in Eigen, one tracker frame
// at a time, composed of the layer classes in layers/. Weights are loaded once
// into pre-laid-out matrices; step() does no allocation and throws nothing.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"
#include "relia/model/anchoring.hpp"
#include "relia/model/dropout_bridge.hpp"
#include "relia/model/features.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/model/grounding.hpp"
#include "relia/model/kernels.hpp"
#include "relia/model/layers/contact_head.hpp"
#include "relia/model/layers/encoder_layer.hpp"
#include "relia/model/layers/gru.hpp"
#include "relia/model/layers/joint_decoder.hpp"
#include "relia/model/layers/layer_norm.hpp"
#include "relia/model/layers/linear.hpp"
#include "relia/model/layers/sparse_linear.hpp"
#include "relia/model/network_config.hpp"
#include "relia/model/transition_blend.hpp"
#include "relia/model/weights.hpp"

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <optional>
#include <vector>

namespace relia::model {

class Animator final : public FrameModel {
public:
    // The weights laid out for the chosen kernels (relia/model/kernels.hpp);
    // by default the CPU's widest path, float weights.
    static Result<Animator> load(const std::filesystem::path& weights_file, KernelChoice kernels = {});
    explicit Animator(const Weights& weights, KernelChoice kernels = {});

    // One tracker frame in, one body pose out; the recurrent state carries over.
    const BodyPose& step(const TrackerInput& input) override;
    // Forget the motion so far (a new session).
    void reset() override;
    bool uses_pelvis() const override { return config_.trackers > kHeadAndHandRoles.size(); }

    // The corrections around the network (model/dropout_bridge.hpp before it,
    // model/transition_blend.hpp, model/anchoring.hpp then model/grounding.hpp
    // after it): on unless switched off, e.g. to evaluate or test the network alone.
    void set_corrections(bool on) { corrections_on_ = on; }
    bool corrections() const { return corrections_on_; }
    // The grounding alone (with the other corrections on): on unless switched off.
    void set_grounding(bool on) { grounding_on_ = on; }
    bool grounding() const { return grounding_on_; }
    // Whether the weights have the contact head (network_config.hpp): then
    // each pose carries each foot's contact probability, and the grounding
    // plants and lifts by it, unless switched off (its fixed thresholds on the
    // network's feet instead, as for weights without one).
    bool has_contact_head() const { return contact_head_.has_value(); }
    void set_learned_contact(bool on) { learned_contact_on_ = on; }
    bool learned_contact() const { return learned_contact_on_ && has_contact_head(); }
    // The floor's height in the trackers' frame (0 unless set).
    void set_floor(float height) { grounding_.set_floor(height); }
    float floor() const { return grounding_.floor(); }

    const NetworkConfig& config() const { return config_; }
    const KernelChoice& kernels() const { return kernels_; }
    const BodyPose& pose() const { return pose_; }

    // The raw network output of the last step, in its canonical frame: 22 x
    // (6D rotation, position). For the parity test against the trainer.
    const Decoded& decoded() const { return decoded_; }

private:
    using Matrix = layers::Matrix;
    using Vector = layers::Vector;

    void encode_regression(const float* features);
    void encode_prediction();
    void build_feedback(const CanonicalFrame& frame);
    void run_transformer();
    void decode(const CanonicalFrame& frame, int valid_trackers);

    NetworkConfig config_;
    KernelChoice kernels_;
    Skeleton skeleton_;
    FeatureBuilder features_;

    // The layers, in the order step() runs them (paper section 3.3).
    layers::SparseLinear regression_sfc_;
    layers::Gru regression_gru_;  // shared by the trackers, a state each
    layers::Linear upsample_;
    layers::SparseLinear prediction_sfc_;
    layers::Gru prediction_gru_;
    layers::Linear expand_;
    Matrix joint_embedding_;
    std::vector<layers::EncoderLayer> encoder_layers_;
    layers::LayerNorm final_norm_;
    layers::JointDecoder decoder_;
    std::optional<layers::ContactHead> contact_head_;
    DropoutBridge dropout_bridge_;
    TransitionBlend transition_blend_;
    Anchoring anchoring_;
    Grounding grounding_;
    bool corrections_on_ = true;
    bool grounding_on_ = true;
    bool learned_contact_on_ = true;
    int head_lost_for_ = 0;  // frames; a return after TransitionBlend::kMinLostFrames lifts the planted feet

    // Recurrent state.
    Matrix tracker_hidden_;  // trackers x d
    Vector prediction_hidden_;
    int history_ = 0;  // frames of own output available for feedback (0, 1 or 2)
    std::array<Eigen::Matrix3f, kJointCount> previous_rotations_, earlier_rotations_;  // root in world
    std::array<Eigen::Vector3f, kJointCount> previous_positions_, earlier_positions_;  // decoded, world

    // Scratch, sized once.
    Vector input_features_, tracker_tokens_, feedback_, prediction_token_;
    Matrix gru_inputs_;  // a row per tracker: its token and validity
    Vector regression_joint_tokens_, prediction_joint_tokens_;
    Matrix tokens_, normed_;
    Decoded decoded_;
    BodyPose pose_;
    BodyPose rest_pose_ = BodyPose::rest();
    GlobalPose global_;
};

}  // namespace relia::model
