// SPDX-License-Identifier: Apache-2.0
#include "relia/train/torch_network.hpp"

#include "relia/model/tensor_names.hpp"

#include <cmath>

namespace relia::train {

namespace names = model::tensor_names;
namespace {

torch::Tensor from_values(const std::vector<float>& values, const std::vector<std::uint32_t>& shape)
{
    std::vector<std::int64_t> dims(shape.begin(), shape.end());
    return torch::from_blob(const_cast<float*>(values.data()), dims, torch::kFloat32).clone();
}

// The initial value of a tensor of the layout: PyTorch's usual uniform
// +-1/sqrt(fan-in) for weights, zero biases, unit norms, and a decoder biased
// towards the identity rotation so training starts from a plausible body.
}  // namespace

torch::Tensor initial_value(const model::TensorSpec& spec, std::uint32_t gru_width)
{
    std::vector<std::int64_t> dims(spec.shape.begin(), spec.shape.end());
    const std::string& n = spec.name;
    const auto ends_with = [&](std::string_view s) {
        return n.size() >= s.size() && n.compare(n.size() - s.size(), s.size(), s) == 0;
    };
    if (n.find(".gru.") != std::string::npos) {
        const double bound = 1.0 / std::sqrt(static_cast<double>(gru_width));
        return torch::empty(dims).uniform_(-bound, bound);
    }
    if (n.find("norm") != std::string::npos && ends_with(".weight")) return torch::ones(dims);
    if (ends_with("embedding")) return torch::randn(dims) * 0.02;
    if (n == names::join(names::kDecoderOut, names::kBias)) {
        torch::Tensor b = torch::zeros(dims);
        b.select(1, 0).fill_(1.0);
        b.select(1, 4).fill_(1.0);
        return b;
    }
    if (ends_with("bias")) return torch::zeros(dims);
    const double bound = 1.0 / std::sqrt(static_cast<double>(spec.shape.back()));
    return torch::empty(dims).uniform_(-bound, bound);
}

namespace {

torch::Tensor gru_cell(const torch::Tensor& x, const torch::Tensor& h, const torch::Tensor& w_ih,
                       const torch::Tensor& w_hh, const torch::Tensor& b_ih, const torch::Tensor& b_hh)
{
    const auto gi = torch::addmm(b_ih, x, w_ih.t()).chunk(3, 1);
    const auto gh = torch::addmm(b_hh, h, w_hh.t()).chunk(3, 1);
    const torch::Tensor r = torch::sigmoid(gi[0] + gh[0]);
    const torch::Tensor z = torch::sigmoid(gi[1] + gh[1]);
    const torch::Tensor n = torch::tanh(gi[2] + r * gh[2]);
    return (1 - z) * n + z * h;
}

}  // namespace

torch::Tensor matrix_from_sixd(const torch::Tensor& sixd)
{
    const torch::Tensor a1 = sixd.narrow(-1, 0, 3);
    const torch::Tensor a2 = sixd.narrow(-1, 3, 3);
    const torch::Tensor b1 = a1 / a1.norm(2, -1, true).clamp_min(1e-12);
    const torch::Tensor u = a2 - (b1 * a2).sum(-1, true) * b1;
    const torch::Tensor b2 = u / u.norm(2, -1, true).clamp_min(1e-12);
    const torch::Tensor b3 = torch::cross(b1, b2, -1);
    return torch::stack({b1, b2, b3}, -1);
}

torch::Tensor sixd_from_matrix(const torch::Tensor& m) { return torch::cat({m.select(-1, 0), m.select(-1, 1)}, -1); }

torch::Tensor transformer_encoder(torch::Tensor z, const ParameterLookup& p, const std::string& prefix,
                                  std::uint32_t layers, std::uint32_t heads)
{
    const std::int64_t batch = z.size(0), tokens = z.size(1), w = z.size(2);
    const std::int64_t head_width = w / heads;
    const double scale = 1.0 / std::sqrt(static_cast<double>(head_width));
    const auto linear = [&](const torch::Tensor& x, const std::string& name) {
        return torch::linear(x, p(names::join(name, names::kWeight)), p(names::join(name, names::kBias)));
    };
    const auto norm = [&](const torch::Tensor& x, const std::string& name) {
        return torch::layer_norm(x, {w}, p(names::join(name, names::kWeight)), p(names::join(name, names::kBias)),
                                 1e-5);
    };
    for (std::uint32_t l = 0; l < layers; ++l) {
        const std::string layer = names::encoder_layer(prefix, l);
        const torch::Tensor qkv =
            linear(norm(z, names::join(layer, names::kNorm1)), names::join(layer, names::kAttentionIn));
        const auto split = [&](int part) {
            return qkv.narrow(2, part * w, w)
                .view({batch, tokens, static_cast<std::int64_t>(heads), head_width})
                .transpose(1, 2);
        };
        const torch::Tensor weights = torch::softmax(torch::matmul(split(0), split(1).transpose(-1, -2)) * scale, -1);
        const torch::Tensor attended = torch::matmul(weights, split(2)).transpose(1, 2).reshape({batch, tokens, w});
        z = z + linear(attended, names::join(layer, names::kAttentionOut));
        z = z +
            linear(torch::relu(linear(norm(z, names::join(layer, names::kNorm2)), names::join(layer, names::kFfnIn))),
                   names::join(layer, names::kFfnOut));
    }
    return norm(z, names::join(prefix, names::kFinalNorm));
}

TorchNetwork::TorchNetwork(const model::NetworkConfig& config, bool contact_head)
    : config_(config),
      regression_blocks_(model::regression_blocks(config)),
      prediction_blocks_(model::prediction_blocks(config))
{
    torch::NoGradGuard no_grad;
    for (const model::TensorSpec& spec : model::weight_layout(config)) {
        names_.push_back(spec.name);
        parameters_.push_back(initial_value(spec, config.width).set_requires_grad(true));
    }
    body_parameters_ = parameters_.size();
    if (contact_head) add_contact_head();
}

TorchNetwork::TorchNetwork(const model::Weights& weights, bool contact_head)
    : config_(weights.config),
      regression_blocks_(model::regression_blocks(weights.config)),
      prediction_blocks_(model::prediction_blocks(weights.config))
{
    body_parameters_ = model::weight_layout(weights.config).size();  // the file's order: the body's first
    for (const model::Tensor& t : weights.tensors) {
        names_.push_back(t.name);
        parameters_.push_back(from_values(t.values, t.shape).set_requires_grad(true));
    }
    contact_head_ = weights.has_contact_head();
    if (contact_head && !contact_head_) add_contact_head();
}

void TorchNetwork::add_contact_head()
{
    torch::NoGradGuard no_grad;
    for (const model::TensorSpec& spec : model::contact_layout(config_)) {
        names_.push_back(spec.name);
        parameters_.push_back(initial_value(spec, config_.width).set_requires_grad(true));
    }
    contact_head_ = true;
}

const torch::Tensor& TorchNetwork::p(const std::string& name) const
{
    for (std::size_t i = 0; i < names_.size(); ++i)
        if (names_[i] == name) return parameters_[i];
    throw std::logic_error("no tensor " + name);  // a programming error: the layout defines every name
}

model::Weights TorchNetwork::to_weights() const
{
    model::Weights w{config_, {}};
    for (std::size_t i = 0; i < names_.size(); ++i) {
        const torch::Tensor t = parameters_[i].detach().contiguous().to(torch::kFloat32);
        model::Tensor out{names_[i], {}, std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + t.numel())};
        for (auto d : t.sizes()) out.shape.push_back(static_cast<std::uint32_t>(d));
        w.tensors.push_back(std::move(out));
    }
    return w;
}

torch::Tensor TorchNetwork::linear(const torch::Tensor& x, std::string_view module) const
{
    return torch::linear(x, p(names::join(module, names::kWeight)), p(names::join(module, names::kBias)));
}

// The blocks lie back to back along both the inputs and the outputs
// (network_config.cpp), so the sparse FC is their block-diagonal matrix.
torch::Tensor TorchNetwork::block_diagonal(std::string_view module, const std::vector<model::SparseBlock>& blocks) const
{
    std::vector<torch::Tensor> parts;
    for (std::size_t i = 0; i < blocks.size(); ++i) parts.push_back(p(names::block(module, i)));
    return torch::block_diag(parts);
}

torch::Tensor TorchNetwork::sparse(const torch::Tensor& x, const torch::Tensor& block_diagonal,
                                   std::string_view module) const
{
    return torch::linear(x.narrow(1, 0, block_diagonal.size(1)), block_diagonal, p(names::join(module, names::kBias)));
}

torch::Tensor TorchNetwork::gru(const torch::Tensor& x, const torch::Tensor& h, std::string_view module) const
{
    return gru_cell(x, h, p(names::join(module, names::kWeightIh)), p(names::join(module, names::kWeightHh)),
                    p(names::join(module, names::kBiasIh)), p(names::join(module, names::kBiasHh)));
}

// Regression path: sparse FC per tracker, GRU per tracker, upsampling to 22 tokens.
torch::Tensor TorchNetwork::regression_tokens(const torch::Tensor& x, Recurrence& state) const
{
    const std::int64_t batch = x.size(0), t = config_.trackers, d = config_.width;
    const torch::Tensor tokens = sparse(x, state.regression_sfc, names::kRegressionSfc).view({batch, t, d});
    const torch::Tensor validity = x.narrow(1, t * model::kTrackerFeatures, t).unsqueeze(2);
    state.tracker_hidden =
        gru(torch::cat({tokens, validity}, 2).view({batch * t, d + 1}), state.tracker_hidden, names::kRegressionGru);
    return linear(state.tracker_hidden.view({batch, t * d}), names::kUpsample).view({batch, kJointCount, d});
}

// y(t-1) in this step's canonical frame (zero before the first output), FeedbackLayout order.
torch::Tensor TorchNetwork::feedback(const Recurrence& state, const torch::Tensor& frame_rotation,
                                     const torch::Tensor& origin) const
{
    const std::int64_t batch = frame_rotation.size(0);
    const auto options = frame_rotation.options();
    if (state.history == 0) return torch::zeros({batch, model::kFeedbackFeatures}, options);
    const torch::Tensor identity6 =
        torch::tensor({1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}, options).expand({batch, kJointCount, 6});
    const torch::Tensor root = torch::matmul(frame_rotation.transpose(1, 2), state.previous_rotations.select(1, 0));
    const torch::Tensor local =
        torch::cat({root.unsqueeze(1), state.previous_rotations.narrow(1, 1, kJointCount - 1)}, 1);
    const torch::Tensor rotation_velocity =
        state.history > 1
            ? sixd_from_matrix(torch::matmul(state.earlier_rotations.transpose(-1, -2), state.previous_rotations))
            : identity6;
    const torch::Tensor to_canonical = frame_rotation.unsqueeze(1);  // row vectors times R = R^T v
    const torch::Tensor position =
        torch::matmul((state.previous_positions - origin).unsqueeze(-2), to_canonical).squeeze(-2);
    const torch::Tensor velocity =
        state.history > 1
            ? torch::matmul((state.previous_positions - state.earlier_positions).unsqueeze(-2), to_canonical)
                  .squeeze(-2)
            : torch::zeros_like(position);
    return torch::cat(
        {sixd_from_matrix(local).flatten(1), rotation_velocity.flatten(1), position.flatten(1), velocity.flatten(1)},
        1);
}

// Prediction path: sparse FC over y(t-1), GRU, expansion to 22 tokens.
torch::Tensor TorchNetwork::prediction_tokens(const torch::Tensor& feedback_features, Recurrence& state) const
{
    const std::int64_t batch = feedback_features.size(0), d = config_.width;
    state.prediction_hidden = gru(sparse(feedback_features, state.prediction_sfc, names::kPredictionSfc),
                                  state.prediction_hidden, names::kPredictionGru);
    return linear(state.prediction_hidden, names::kExpand).view({batch, kJointCount, d});
}

// SFC decoder: every joint's own two-layer MLP, all at once: [B, 22, 2d] -> [B, 22, 9].
torch::Tensor TorchNetwork::decode_joints(const torch::Tensor& z) const
{
    const torch::Tensor hidden =
        torch::relu(torch::einsum("bji,joi->bjo", {z, p(names::join(names::kDecoderHidden, names::kWeight))}) +
                    p(names::join(names::kDecoderHidden, names::kBias)));
    return torch::einsum("bji,joi->bjo", {hidden, p(names::join(names::kDecoderOut, names::kWeight))}) +
           p(names::join(names::kDecoderOut, names::kBias));
}

// The contact head: per foot, its own two-layer MLP over its ankle's and
// foot's tokens: [B, 22, 2d] -> [B, 2] logits.
torch::Tensor TorchNetwork::contact_logits(const torch::Tensor& z) const
{
    std::vector<torch::Tensor> sides;
    for (const auto& tokens : model::kContactTokens)
        sides.push_back(z.index_select(1, torch::tensor({tokens[0], tokens[1]}, torch::kLong)).flatten(1));
    const torch::Tensor legs = torch::stack(sides, 1);  // [B, 2, 2 x 2d]
    const torch::Tensor hidden =
        torch::relu(torch::einsum("bsi,soi->bso", {legs, p(names::join(names::kContactHidden, names::kWeight))}) +
                    p(names::join(names::kContactHidden, names::kBias)));
    return (torch::einsum("bsi,soi->bso", {hidden, p(names::join(names::kContactOut, names::kWeight))}) +
            p(names::join(names::kContactOut, names::kBias)))
        .squeeze(-1);
}

SequenceOutput TorchNetwork::forward(const SequenceInput& input) const
{
    const std::int64_t batch = input.features.size(0), length = input.features.size(1);
    const auto options = input.features.options();
    Recurrence state;
    state.tracker_hidden = torch::zeros({batch * config_.trackers, config_.width}, options);
    state.prediction_hidden = torch::zeros({batch, config_.width}, options);
    state.regression_sfc = block_diagonal(names::kRegressionSfc, regression_blocks_);
    state.prediction_sfc = block_diagonal(names::kPredictionSfc, prediction_blocks_);
    std::vector<torch::Tensor> rotations, positions, decoded, contact;
    for (std::int64_t step = 0; step < length; ++step) {
        const torch::Tensor x = input.features.select(1, step);
        const torch::Tensor frame_rotation = input.rotation.select(1, step);     // [B, 3, 3]
        const torch::Tensor origin = input.origin.select(1, step).unsqueeze(1);  // [B, 1, 3]

        const torch::Tensor regression = regression_tokens(x, state);
        const torch::Tensor prediction = prediction_tokens(feedback(state, frame_rotation, origin), state);
        // Joint-relation Transformer over the 22 joint tokens.
        const torch::Tensor z = transformer_encoder(
            torch::cat({regression, prediction}, 2) + p(std::string(names::kJointEmbedding)),
            [&](const std::string& n) -> const torch::Tensor& { return p(n); }, std::string(names::kTransformer),
            config_.layers, config_.heads);
        const torch::Tensor out = decode_joints(z);
        const torch::Tensor rotation = matrix_from_sixd(out.narrow(2, 0, 6));
        const torch::Tensor position = out.narrow(2, 6, 3);

        // This step's output, in the world, for the next step's feedback.
        const torch::Tensor world_root = torch::matmul(frame_rotation, rotation.select(1, 0));
        state.earlier_rotations = state.previous_rotations;
        state.earlier_positions = state.previous_positions;
        state.previous_rotations = torch::cat({world_root.unsqueeze(1), rotation.narrow(1, 1, kJointCount - 1)}, 1);
        state.previous_positions =
            torch::matmul(position.unsqueeze(-2), frame_rotation.transpose(1, 2).unsqueeze(1)).squeeze(-2) + origin;
        state.history = std::min(state.history + 1, 2);

        rotations.push_back(rotation);
        positions.push_back(position);
        decoded.push_back(out);
        if (contact_head_) contact.push_back(contact_logits(z));
    }
    return {torch::stack(rotations, 1), torch::stack(positions, 1), torch::stack(decoded, 1),
            contact_head_ ? torch::stack(contact, 1) : torch::Tensor()};
}

}  // namespace relia::train
