// SPDX-License-Identifier: Apache-2.0
// A network of random weights (normal, mean 0, `sd`; norm gains around 1),
// deterministic for a seed: for tests and benchmarks that need no training.
#pragma once

#include "relia/model/weights.hpp"

#include <random>

namespace relia::testing {

// `contact_head`: with the contact head's tensors too (model::contact_layout).
inline model::Weights random_weights(const model::NetworkConfig& config, unsigned seed = 1, float sd = 0.1f,
                                     bool contact_head = false)
{
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0.0f, sd);
    model::Weights w{config, {}};
    for (const model::TensorSpec& spec : model::weight_layout(config, contact_head)) {
        model::Tensor t{spec.name, spec.shape, std::vector<float>(spec.size())};
        const bool gain = spec.name.find("norm") != std::string::npos && spec.name.ends_with(".weight");
        for (float& v : t.values) v = n(rng) + (gain ? 1.0f : 0.0f);
        w.tensors.push_back(std::move(t));
    }
    return w;
}

}  // namespace relia::testing
