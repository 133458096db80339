#include "relia/model/layers/linear.hpp"

#include "relia/model/tensor_names.hpp"

namespace relia::model::layers {

namespace names = tensor_names;

Linear::Linear(const Weights& weights, std::string_view module)
    : weight_(matrix(tensor(weights, names::join(module, names::kWeight)))),
      bias_(vector(tensor(weights, names::join(module, names::kBias))))
{
}

void Linear::apply(const float* in, float* out) const
{
    Eigen::Map<Vector> y(out, outputs());
    y.noalias() = weight_ * Eigen::Map<const Vector>(in, inputs());
    y += bias_;
}

void Linear::apply_rows(const Matrix& in, Matrix& out) const
{
    for (Eigen::Index j = 0; j < in.rows(); ++j) {
        out.row(j).noalias() = (weight_ * in.row(j).transpose()).transpose();
        out.row(j) += bias_.transpose();
    }
}

}  // namespace relia::model::layers
