#include "relia/model/layers/gru.hpp"

#include "relia/model/tensor_names.hpp"

#include <cmath>

namespace relia::model::layers {
namespace {

namespace names = tensor_names;

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

}  // namespace

Gru::Gru(const Weights& weights, std::string_view module)
    : weight_ih_(matrix(tensor(weights, names::join(module, names::kWeightIh)))),
      weight_hh_(matrix(tensor(weights, names::join(module, names::kWeightHh)))),
      bias_ih_(vector(tensor(weights, names::join(module, names::kBiasIh)))),
      bias_hh_(vector(tensor(weights, names::join(module, names::kBiasHh)))),
      gates_ih_(Vector::Zero(weight_ih_.rows())),
      gates_hh_(Vector::Zero(weight_hh_.rows()))
{
}

void Gru::step(const float* input, float* state)
{
    const int h = hidden();
    Eigen::Map<Vector> hidden_state(state, h);
    gates_ih_.noalias() = weight_ih_ * Eigen::Map<const Vector>(input, inputs());
    gates_ih_ += bias_ih_;
    gates_hh_.noalias() = weight_hh_ * hidden_state;
    gates_hh_ += bias_hh_;
    for (int k = 0; k < h; ++k) {
        const float r = sigmoid(gates_ih_[k] + gates_hh_[k]);
        const float z = sigmoid(gates_ih_[h + k] + gates_hh_[h + k]);
        const float n = std::tanh(gates_ih_[2 * h + k] + r * gates_hh_[2 * h + k]);
        hidden_state[k] = (1.0f - z) * n + z * hidden_state[k];
    }
}

}  // namespace relia::model::layers
