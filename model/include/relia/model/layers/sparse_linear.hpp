// SPDX-License-Identifier: Apache-2.0
// The sparse FC of the paper's encoders: a block-diagonal linear layer, one
// dense block per input group (network_config.hpp lays the blocks out).
#pragma once

#include "relia/model/layers/layer_weights.hpp"
#include "relia/model/network_config.hpp"

#include <vector>

namespace relia::model::layers {

class SparseLinear {
public:
    SparseLinear() = default;
    // MODULE.blockI [out_size, in_size] for each block, and MODULE.bias.
    SparseLinear(const Weights& weights, std::string_view module, std::vector<SparseBlock> blocks);

    int outputs() const { return static_cast<int>(bias_.size()); }
    void apply(const float* in, float* out) const;

private:
    std::vector<SparseBlock> blocks_;
    std::vector<Matrix> weights_;  // per block
    Vector bias_;
};

}  // namespace relia::model::layers
