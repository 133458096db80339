// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/encoder_layer.hpp"

#include "relia/model/tensor_names.hpp"

#include <cmath>

namespace relia::model::layers {

namespace names = tensor_names;

EncoderLayer::EncoderLayer(const Weights& weights, std::string_view layer, int heads, int tokens, KernelChoice kernels)
    : norm1_(weights, names::join(layer, names::kNorm1)),
      norm2_(weights, names::join(layer, names::kNorm2)),
      attention_in_(weights, names::join(layer, names::kAttentionIn), kernels),
      attention_out_(weights, names::join(layer, names::kAttentionOut), kernels),
      ffn_in_(weights, names::join(layer, names::kFfnIn), kernels),
      ffn_out_(weights, names::join(layer, names::kFfnOut), kernels),
      heads_(heads)
{
    const int width = attention_out_.outputs();
    normed_.setZero(tokens, width);
    qkv_.setZero(tokens, attention_in_.outputs());
    attention_.setZero(tokens, width);
    ffn_hidden_.setZero(tokens, ffn_in_.outputs());
    scores_.setZero(tokens, tokens);
    const int head_width = width / heads;
    keys_ = PackedLinear::for_activations(tokens, head_width, kernels.path);
    values_ = PackedLinear::for_activations(head_width, tokens, kernels.path);
}

void EncoderLayer::attend()
{
    const int tokens = static_cast<int>(qkv_.rows()), stride = static_cast<int>(qkv_.cols());
    const int width = static_cast<int>(attention_.cols());
    const int head_width = width / heads_;
    const float scale = 1.0f / std::sqrt(static_cast<float>(head_width));
    for (int h = 0; h < heads_; ++h) {
        const float* q = qkv_.data() + h * head_width;
        keys_.load(q + width, stride);
        keys_.apply(q, tokens, stride, scores_.data(), tokens);
        for (Eigen::Index i = 0; i < scores_.rows(); ++i) {
            const float top = scores_.row(i).maxCoeff();
            scores_.row(i) = ((scores_.row(i).array() - top) * scale).exp().matrix();
            scores_.row(i) /= scores_.row(i).sum();
        }
        values_.load_transposed(q + 2 * width, stride);
        values_.apply(scores_.data(), tokens, tokens, attention_.data() + h * head_width, width);
    }
}

void EncoderLayer::apply(Matrix& tokens)
{
    // Self-attention (pre-norm, residual).
    norm1_.apply_rows(tokens, normed_);
    attention_in_.apply_rows(normed_, qkv_);
    attend();
    attention_out_.apply_rows(attention_, tokens, Epilogue::Accumulate);
    // Feed-forward (pre-norm, residual).
    norm2_.apply_rows(tokens, normed_);
    ffn_in_.apply_rows(normed_, ffn_hidden_, Epilogue::Relu);
    ffn_out_.apply_rows(ffn_hidden_, tokens, Epilogue::Accumulate);
}

}  // namespace relia::model::layers
