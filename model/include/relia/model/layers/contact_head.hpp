// SPDX-License-Identifier: Apache-2.0
// The contact head (network_config.hpp, contact_layout): each foot's
// probability of standing, from its ankle's and foot's final tokens.
#pragma once

#include "relia/model/kernels.hpp"
#include "relia/model/layers/layer_weights.hpp"
#include "relia/model/network_config.hpp"

#include <array>

namespace relia::model::layers {

class ContactHead {
public:
    ContactHead() = default;
    // contact.hidden.{weight [2, h, 2w], bias [2, h]}, contact.out.{weight [2, 1, h], bias [2, 1]}.
    ContactHead(const Weights& weights, int token_width, KernelChoice kernels);
    // The normed joint tokens in (one row a joint), each foot's probability
    // out (left, right); allocates nothing.
    std::array<float, 2> apply(const Matrix& tokens);

private:
    std::array<PackedLinear, kContactTokens.size()> hidden_, out_;
    Vector input_, scratch_;
};

}  // namespace relia::model::layers
