// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/layer_weights.hpp"

#include <string>

namespace relia::model::layers {

const Tensor& tensor(const Weights& weights, std::string_view name) { return *weights.find(name); }

Matrix matrix(const Tensor& t) { return matrix(t, t.shape[0], t.shape[1]); }

Matrix matrix(const Tensor& t, std::size_t rows, std::size_t cols, std::size_t offset)
{
    return Eigen::Map<const Matrix>(t.values.data() + offset, static_cast<Eigen::Index>(rows),
                                    static_cast<Eigen::Index>(cols));
}

Vector vector(const Tensor& t)
{
    return Eigen::Map<const Vector>(t.values.data(), static_cast<Eigen::Index>(t.values.size()));
}

}  // namespace relia::model::layers
