// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/layer_norm.hpp"

#include "relia/model/tensor_names.hpp"

#include <cmath>

namespace relia::model::layers {

namespace names = tensor_names;

LayerNorm::LayerNorm(const Weights& weights, std::string_view module)
    : weight_(vector(tensor(weights, names::join(module, names::kWeight)))),
      bias_(vector(tensor(weights, names::join(module, names::kBias))))
{
}

void LayerNorm::apply_rows(const Matrix& in, Matrix& out) const
{
    for (Eigen::Index j = 0; j < in.rows(); ++j) {
        const float mean = in.row(j).mean();
        const float variance = (in.row(j).array() - mean).square().mean();
        const float scale = 1.0f / std::sqrt(variance + kEpsilon);
        out.row(j) =
            ((in.row(j).array() - mean) * scale * weight_.transpose().array() + bias_.transpose().array()).matrix();
    }
}

}  // namespace relia::model::layers
