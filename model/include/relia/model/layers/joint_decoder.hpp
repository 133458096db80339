// SPDX-License-Identifier: Apache-2.0
// The SFC decoder: a two-layer MLP per joint (token -> d -> 9: 6D rotation
// and position), each joint with its own weights.
#pragma once

#include "relia/model/frame_model.hpp"
#include "relia/model/kernels.hpp"
#include "relia/model/layers/layer_weights.hpp"
#include "relia/model/network_config.hpp"

#include <array>

namespace relia::model::layers {

class JointDecoder {
public:
    JointDecoder() = default;
    // decoder.hidden.{weight [22, d, 2d], bias [22, d]}, decoder.out.{weight [22, 9, d], bias [22, 9]}.
    JointDecoder(const Weights& weights, int hidden_width, int token_width, KernelChoice kernels);
    // One token row per joint in, one decoded row per joint out; allocates nothing.
    void apply(const Matrix& tokens, Decoded& out);

private:
    std::array<PackedLinear, kJointCount> hidden_, out_;
    Vector scratch_;
};

}  // namespace relia::model::layers
