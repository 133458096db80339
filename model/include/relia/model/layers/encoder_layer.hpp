// SPDX-License-Identifier: Apache-2.0
// One pre-norm Transformer encoder layer over the joint tokens (a row each):
// tokens += attention(norm1(tokens)); tokens += ffn(norm2(tokens)), with a
// ReLU feed-forward and multi-head self-attention, no dropout. Every
// projection is one product over all tokens, with its bias, ReLU or residual
// add fused into the kernel's epilogue.
#pragma once

#include "relia/model/kernels.hpp"
#include "relia/model/layers/layer_norm.hpp"
#include "relia/model/layers/layer_weights.hpp"
#include "relia/model/layers/linear.hpp"

#include <string_view>

namespace relia::model::layers {

class EncoderLayer {
public:
    // ENCODER.layerL.{norm1, attention.in, attention.out, norm2, ffn.in, ffn.out};
    // scratch sized for `tokens` rows.
    EncoderLayer(const Weights& weights, std::string_view layer, int heads, int tokens, KernelChoice kernels);
    // Updates `tokens` in place; allocates nothing.
    void apply(Matrix& tokens);

private:
    void attend();  // qkv_ -> attention_, head by head

    LayerNorm norm1_, norm2_;
    Linear attention_in_, attention_out_, ffn_in_, ffn_out_;
    int heads_;
    // One head's keys (tokens x head width) and values (head width x tokens),
    // laid out each frame for the kernels: the scores and the weighted sum are
    // products like the projections.
    PackedLinear keys_, values_;
    Matrix normed_, qkv_, attention_, ffn_hidden_, scores_;  // scratch
};

}  // namespace relia::model::layers
