#include "relia/model/layers/joint_decoder.hpp"

#include "relia/model/tensor_names.hpp"

namespace relia::model::layers {

namespace names = tensor_names;

JointDecoder::JointDecoder(const Weights& weights, int hidden_width, int token_width)
{
    const auto d = static_cast<std::size_t>(hidden_width), width = static_cast<std::size_t>(token_width);
    const Tensor& hidden = tensor(weights, names::join(names::kDecoderHidden, names::kWeight));
    const Tensor& out = tensor(weights, names::join(names::kDecoderOut, names::kWeight));
    for (std::size_t j = 0; j < kJointCount; ++j) {
        hidden_[j] = matrix(hidden, d, width, j * d * width);
        out_[j] = matrix(out, kDecodedPerJoint, d, j * kDecodedPerJoint * d);
    }
    hidden_bias_ = matrix(tensor(weights, names::join(names::kDecoderHidden, names::kBias)), kJointCount, d);
    out_bias_ = matrix(tensor(weights, names::join(names::kDecoderOut, names::kBias)), kJointCount, kDecodedPerJoint);
    scratch_.setZero(hidden_width);
}

void JointDecoder::apply(const Matrix& tokens, Decoded& out)
{
    for (int j = 0; j < kJointCount; ++j) {
        scratch_.noalias() = hidden_[j] * tokens.row(j).transpose();
        scratch_ = (scratch_ + hidden_bias_.row(j).transpose()).cwiseMax(0.0f);
        out.row(j).noalias() = (out_[j] * scratch_).transpose();
        out.row(j) += out_bias_.row(j);
    }
}

}  // namespace relia::model::layers
