// SPDX-License-Identifier: Apache-2.0
// A fully connected layer, y = W x + b (W is [out, in] as in PyTorch), its
// weights packed for the chosen kernel (relia/model/kernels.hpp).
#pragma once

#include "relia/model/kernels.hpp"
#include "relia/model/layers/layer_weights.hpp"

namespace relia::model::layers {

class Linear {
public:
    Linear() = default;
    // MODULE.weight and MODULE.bias.
    Linear(const Weights& weights, std::string_view module, KernelChoice kernels);
    int inputs() const { return packed_.depth(); }
    int outputs() const { return packed_.outputs(); }
    // One vector: `out` = W `in` + b.
    void apply(const float* in, float* out) const;
    // Every row of `in` (one token a row) into the same row of `out`, all in
    // one matrix product: out = in W^T + b, then the epilogue.
    void apply_rows(const Matrix& in, Matrix& out, Epilogue epilogue = Epilogue::Store) const;

private:
    PackedLinear packed_;
};

}  // namespace relia::model::layers
