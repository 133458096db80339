// PyTorch's GRU cell, one time step: gates r, z, n; h' = (1 - z) n + z h.
#pragma once

#include "relia/model/layers/layer_weights.hpp"

namespace relia::model::layers {

class Gru {
public:
    Gru() = default;
    // MODULE.weight_ih [3h, in], MODULE.weight_hh [3h, h], MODULE.bias_ih, MODULE.bias_hh.
    Gru(const Weights& weights, std::string_view module);

    int inputs() const { return static_cast<int>(weight_ih_.cols()); }
    int hidden() const { return static_cast<int>(weight_hh_.cols()); }

    // Advances `state` (hidden() floats) by one step on `input`; allocates nothing.
    void step(const float* input, float* state);

private:
    Matrix weight_ih_, weight_hh_;
    Vector bias_ih_, bias_hh_;
    Vector gates_ih_, gates_hh_;  // scratch
};

}  // namespace relia::model::layers
