// SPDX-License-Identifier: Apache-2.0
// Reading a layer's tensors out of a loaded weights file, laid out once as
// the matrices the layers compute with.
#pragma once

#include "relia/model/weights.hpp"

#include <Eigen/Core>
#include <string_view>

namespace relia::model::layers {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vector = Eigen::VectorXf;

// parse_weights() guarantees every tensor of the layout is present with its
// shape, so these look-ups cannot fail on a loaded file.
const Tensor& tensor(const Weights& weights, std::string_view name);
// `rows` x `cols` values of `t` from `offset`, row-major; all of a 2-D tensor by default.
Matrix matrix(const Tensor& t);
Matrix matrix(const Tensor& t, std::size_t rows, std::size_t cols, std::size_t offset = 0);
Vector vector(const Tensor& t);

}  // namespace relia::model::layers
