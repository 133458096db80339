// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/gru.hpp"

#include "relia/model/tensor_names.hpp"

#include <cmath>

namespace relia::model::layers {
namespace {

namespace names = tensor_names;

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

PackedLinear pack(const Weights& weights, std::string_view module, std::string_view weight, std::string_view bias,
                  KernelChoice kernels)
{
    const Tensor& w = tensor(weights, names::join(module, weight));
    return PackedLinear(w.values.data(), tensor(weights, names::join(module, bias)).values.data(),
                        static_cast<int>(w.shape[0]), static_cast<int>(w.shape[1]), kernels);
}

}  // namespace

Gru::Gru(const Weights& weights, std::string_view module, int sequences, KernelChoice kernels)
    : input_gates_(pack(weights, module, names::kWeightIh, names::kBiasIh, kernels)),
      hidden_gates_(pack(weights, module, names::kWeightHh, names::kBiasHh, kernels))
{
    gates_ih_.setZero(sequences, input_gates_.outputs());
    gates_hh_.setZero(sequences, hidden_gates_.outputs());
}

void Gru::step(const float* input_rows, float* states, int count)
{
    const int h = hidden();
    input_gates_.apply(input_rows, count, inputs(), gates_ih_.data(), 3 * h);
    hidden_gates_.apply(states, count, h, gates_hh_.data(), 3 * h);
    for (int s = 0; s < count; ++s) {
        const float* ih = gates_ih_.row(s).data();
        const float* hh = gates_hh_.row(s).data();
        float* state = states + static_cast<std::ptrdiff_t>(s) * h;
        for (int k = 0; k < h; ++k) {
            const float r = sigmoid(ih[k] + hh[k]);
            const float z = sigmoid(ih[h + k] + hh[h + k]);
            const float n = std::tanh(ih[2 * h + k] + r * hh[2 * h + k]);
            state[k] = (1.0f - z) * n + z * state[k];
        }
    }
}

}  // namespace relia::model::layers
