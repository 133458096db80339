// A fully connected layer, y = W x + b (W is [out, in] as in PyTorch).
#pragma once

#include "relia/model/layers/layer_weights.hpp"

namespace relia::model::layers {

class Linear {
public:
    Linear() = default;
    // MODULE.weight and MODULE.bias.
    Linear(const Weights& weights, std::string_view module);

    int inputs() const { return static_cast<int>(weight_.cols()); }
    int outputs() const { return static_cast<int>(weight_.rows()); }

    // One vector: `out` = W `in` + b.
    void apply(const float* in, float* out) const;
    // Every row of `in` (one token a row) into the same row of `out`.
    void apply_rows(const Matrix& in, Matrix& out) const;

private:
    Matrix weight_;
    Vector bias_;
};

}  // namespace relia::model::layers
