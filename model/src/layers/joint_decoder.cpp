// SPDX-License-Identifier: Apache-2.0
#include "relia/model/layers/joint_decoder.hpp"

#include "relia/model/tensor_names.hpp"

namespace relia::model::layers {

namespace names = tensor_names;

JointDecoder::JointDecoder(const Weights& weights, int hidden_width, int token_width, KernelChoice kernels)
{
    const auto d = static_cast<std::size_t>(hidden_width), width = static_cast<std::size_t>(token_width);
    const Tensor& hidden = tensor(weights, names::join(names::kDecoderHidden, names::kWeight));
    const Tensor& hidden_bias = tensor(weights, names::join(names::kDecoderHidden, names::kBias));
    const Tensor& out = tensor(weights, names::join(names::kDecoderOut, names::kWeight));
    const Tensor& out_bias = tensor(weights, names::join(names::kDecoderOut, names::kBias));
    for (std::size_t j = 0; j < kJointCount; ++j) {
        hidden_[j] = PackedLinear(hidden.values.data() + j * d * width, hidden_bias.values.data() + j * d, hidden_width,
                                  token_width, kernels);
        out_[j] = PackedLinear(out.values.data() + j * kDecodedPerJoint * d,
                               out_bias.values.data() + j * kDecodedPerJoint, kDecodedPerJoint, hidden_width, kernels);
    }
    scratch_.setZero(hidden_width);
}

void JointDecoder::apply(const Matrix& tokens, Decoded& out)
{
    for (int j = 0; j < kJointCount; ++j) {
        hidden_[j].apply(tokens.row(j).data(), 1, 0, scratch_.data(), 0, Epilogue::Relu);
        out_[j].apply(scratch_.data(), 1, 0, out.row(j).data(), 0);
    }
}

}  // namespace relia::model::layers
