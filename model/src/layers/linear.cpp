// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/linear.hpp"

#include "relia/model/tensor_names.hpp"

namespace relia::model::layers {

namespace names = tensor_names;

Linear::Linear(const Weights& weights, std::string_view module, KernelChoice kernels)
{
    const Tensor& weight = tensor(weights, names::join(module, names::kWeight));
    packed_ = PackedLinear(weight.values.data(), tensor(weights, names::join(module, names::kBias)).values.data(),
                           static_cast<int>(weight.shape[0]), static_cast<int>(weight.shape[1]), kernels);
}

void Linear::apply(const float* in, float* out) const { packed_.apply(in, 1, inputs(), out, outputs()); }

void Linear::apply_rows(const Matrix& in, Matrix& out, Epilogue epilogue) const
{
    packed_.apply(in.data(), static_cast<int>(in.rows()), static_cast<int>(in.cols()), out.data(),
                  static_cast<int>(out.cols()), epilogue);
}

}  // namespace relia::model::layers
