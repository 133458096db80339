// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/contact_head.hpp"

#include "relia/model/tensor_names.hpp"

#include <cmath>

namespace relia::model::layers {

namespace names = tensor_names;

ContactHead::ContactHead(const Weights& weights, int token_width, KernelChoice kernels)
{
    constexpr auto h = static_cast<std::size_t>(kContactHiddenWidth);
    const auto in = kContactTokens[0].size() * static_cast<std::size_t>(token_width);
    const Tensor& hidden = tensor(weights, names::join(names::kContactHidden, names::kWeight));
    const Tensor& hidden_bias = tensor(weights, names::join(names::kContactHidden, names::kBias));
    const Tensor& out = tensor(weights, names::join(names::kContactOut, names::kWeight));
    const Tensor& out_bias = tensor(weights, names::join(names::kContactOut, names::kBias));
    for (std::size_t side = 0; side < kContactTokens.size(); ++side) {
        hidden_[side] = PackedLinear(hidden.values.data() + side * h * in, hidden_bias.values.data() + side * h,
                                     static_cast<int>(h), static_cast<int>(in), kernels);
        out_[side] =
            PackedLinear(out.values.data() + side * h, out_bias.values.data() + side, 1, static_cast<int>(h), kernels);
    }
    input_.setZero(static_cast<Eigen::Index>(in));
    scratch_.setZero(static_cast<Eigen::Index>(h));
}

std::array<float, 2> ContactHead::apply(const Matrix& tokens)
{
    std::array<float, 2> probability{};
    const auto width = tokens.cols();
    for (std::size_t side = 0; side < kContactTokens.size(); ++side) {
        for (std::size_t k = 0; k < kContactTokens[side].size(); ++k)
            input_.segment(static_cast<Eigen::Index>(k) * width, width) = tokens.row(kContactTokens[side][k]);
        hidden_[side].apply(input_.data(), 1, 0, scratch_.data(), 0, Epilogue::Relu);
        float logit = 0.0f;
        out_[side].apply(scratch_.data(), 1, 0, &logit, 0);
        probability[side] = 1.0f / (1.0f + std::exp(-logit));
    }
    return probability;
}

}  // namespace relia::model::layers
