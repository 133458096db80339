// SPDX-License-Identifier: Apache-2.0
// Layer normalisation over each row (token), epsilon 1e-5 as in PyTorch.
#pragma once

#include "relia/model/layers/layer_weights.hpp"

namespace relia::model::layers {

class LayerNorm {
public:
    static constexpr float kEpsilon = 1e-5f;

    LayerNorm() = default;
    // MODULE.weight (the gain) and MODULE.bias.
    LayerNorm(const Weights& weights, std::string_view module);

    void apply_rows(const Matrix& in, Matrix& out) const;

private:
    Vector weight_, bias_;
};

}  // namespace relia::model::layers
