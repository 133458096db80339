// SPDX-License-Identifier: Apache-2.0
// PyTorch's GRU cell, one time step: gates r, z, n; h' = (1 - z) n + z h.
// Several sequences that share the weights (the trackers' GRU) step together,
// their gates as one matrix product.
#pragma once

#include "relia/model/kernels.hpp"
#include "relia/model/layers/layer_weights.hpp"

namespace relia::model::layers {

class Gru {
public:
    Gru() = default;
    // MODULE.weight_ih [3h, in], MODULE.weight_hh [3h, h], MODULE.bias_ih,
    // MODULE.bias_hh; scratch for up to `sequences` states stepped at once.
    Gru(const Weights& weights, std::string_view module, int sequences, KernelChoice kernels);
    int inputs() const { return input_gates_.depth(); }
    int hidden() const { return hidden_gates_.depth(); }
    // Advances `states` (`count` <= sequences rows of hidden() floats, back to
    // back) by one step on `input_rows` (`count` rows of inputs() floats);
    // allocates nothing.
    void step(const float* input_rows, float* states, int count = 1);

private:
    PackedLinear input_gates_, hidden_gates_;
    Matrix gates_ih_, gates_hh_;  // scratch, a row per sequence
};

}  // namespace relia::model::layers
