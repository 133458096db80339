// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/sparse_linear.hpp"

#include "relia/model/tensor_names.hpp"

namespace relia::model::layers {

namespace names = tensor_names;

SparseLinear::SparseLinear(const Weights& weights, std::string_view module, std::vector<SparseBlock> blocks)
    : blocks_(std::move(blocks)),
      bias_(vector(tensor(weights, names::join(module, names::kBias))))
{
    for (std::size_t i = 0; i < blocks_.size(); ++i)
        weights_.push_back(matrix(tensor(weights, names::block(module, i)), blocks_[i].out_size, blocks_[i].in_size));
}

void SparseLinear::apply(const float* in, float* out) const
{
    Eigen::Map<Vector> y(out, outputs());
    y = bias_;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
        const SparseBlock& b = blocks_[i];
        y.segment(b.out_offset, b.out_size).noalias() +=
            weights_[i] * Eigen::Map<const Vector>(in + b.in_offset, b.in_size);
    }
}

}  // namespace relia::model::layers
