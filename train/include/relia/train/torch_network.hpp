// SPDX-License-Identifier: Apache-2.0
// The ReliaAvatar network in libtorch, over whole sequences, for training.
// Its weights are the tensors of relia::model::weight_layout(), and its
// forward pass is the same computation as relia::model::Animator::step(),
// batched and differentiable (the parity test holds them to 1e-4).
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/network_config.hpp"
#include "relia/model/weights.hpp"

#include <torch/torch.h>

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace relia::train {

// A batch of sequences, as relia::model::FeatureBuilder prepares them.
struct SequenceInput {
    torch::Tensor features;  // [B, L, feature_count(T)]
    torch::Tensor rotation;  // [B, L, 3, 3] canonical frame -> world
    torch::Tensor origin;    // [B, L, 3]
};

struct SequenceOutput {
    torch::Tensor rotations;  // [B, L, 22, 3, 3] local rotations, joint 0 in the canonical frame
    torch::Tensor positions;  // [B, L, 22, 3] decoded positions, canonical frame
    torch::Tensor decoded;    // [B, L, 22, 9] raw decoder output
    torch::Tensor contact;    // [B, L, 2] each foot's contact logit (left, right); undefined without the head
};

class TorchNetwork {
public:
    // Randomly initialised (seeded by torch::manual_seed beforehand), with
    // the contact head (model::contact_layout) if asked for.
    explicit TorchNetwork(const model::NetworkConfig& config, bool contact_head = false);
    // The weights' tensors; `contact_head` adds a randomly initialised one
    // where the weights have none.
    explicit TorchNetwork(const model::Weights& weights, bool contact_head = false);

    // The autoregressive pass over L steps: the output of step t, turned into
    // the canonical frame of step t + 1, feeds the prediction path; gradients
    // flow through that feedback and through the GRU states.
    SequenceOutput forward(const SequenceInput& input) const;

    const model::NetworkConfig& config() const { return config_; }
    bool has_contact_head() const { return contact_head_; }
    std::vector<torch::Tensor>& parameters() { return parameters_; }
    // Whether parameters()[i] belongs to the contact head (the rest is the body network).
    bool is_contact_parameter(std::size_t i) const { return i >= body_parameters_; }
    model::Weights to_weights() const;

private:
    // The recurrent state the autoregressive pass carries from step to step.
    struct Recurrence {
        torch::Tensor tracker_hidden, prediction_hidden;
        torch::Tensor previous_rotations, earlier_rotations;  // [B, 22, 3, 3]: root in the world, others local
        torch::Tensor previous_positions, earlier_positions;  // [B, 22, 3], world
        int history = 0;                                      // outputs available for feedback (0, 1 or 2)
        // The sparse FCs' blocks as one block-diagonal matrix each, built once
        // a pass: one product a step instead of one per block.
        torch::Tensor regression_sfc, prediction_sfc;
    };

    const torch::Tensor& p(const std::string& name) const;
    torch::Tensor linear(const torch::Tensor& x, std::string_view module) const;
    torch::Tensor block_diagonal(std::string_view module, const std::vector<model::SparseBlock>& blocks) const;
    torch::Tensor sparse(const torch::Tensor& x, const torch::Tensor& block_diagonal, std::string_view module) const;
    torch::Tensor gru(const torch::Tensor& x, const torch::Tensor& h, std::string_view module) const;
    torch::Tensor regression_tokens(const torch::Tensor& x, Recurrence& state) const;
    torch::Tensor feedback(const Recurrence& state, const torch::Tensor& frame_rotation,
                           const torch::Tensor& origin) const;
    torch::Tensor prediction_tokens(const torch::Tensor& feedback_features, Recurrence& state) const;
    torch::Tensor decode_joints(const torch::Tensor& z) const;
    torch::Tensor contact_logits(const torch::Tensor& z) const;
    void add_contact_head();

    model::NetworkConfig config_;
    std::vector<std::string> names_;
    std::vector<torch::Tensor> parameters_;
    std::size_t body_parameters_ = 0;  // parameters_ before the contact head's
    bool contact_head_ = false;
    std::vector<model::SparseBlock> regression_blocks_, prediction_blocks_;
};

// A network's tensors by name.
using ParameterLookup = std::function<const torch::Tensor&(const std::string&)>;

// Pre-norm Transformer encoder layers over tokens z [B, N, W], with the
// tensors PREFIX.layerL.{norm1, attention.in, attention.out, norm2, ffn.in,
// ffn.out} and a final PREFIX.norm: ReLU FFN, no dropout.
torch::Tensor transformer_encoder(torch::Tensor z, const ParameterLookup& p, const std::string& prefix,
                                  std::uint32_t layers, std::uint32_t heads);

// The starting value of a tensor, by its name: PyTorch's uniform
// +-1/sqrt(fan-in) for weights, zero biases, unit norms, small embeddings, a
// decoder biased towards the identity rotation.
torch::Tensor initial_value(const model::TensorSpec& spec, std::uint32_t gru_width);

// Rotation matrices from 6D (first two columns), Gram-Schmidt: [..., 6] -> [..., 3, 3].
torch::Tensor matrix_from_sixd(const torch::Tensor& sixd);
// First two columns: [..., 3, 3] -> [..., 6].
torch::Tensor sixd_from_matrix(const torch::Tensor& m);

}  // namespace relia::train
