// SPDX-License-Identifier: Apache-2.0
// The one table of the network's tensor names: the weight layout
// (network_config.cpp), the Eigen layers that load them (layers/) and the
// torch network that trains them (train/) all spell a name through here.
//
// A tensor is named MODULE.PARAMETER: "regression.gru.weight_ih",
// "transformer.layer0.attention.in.bias", "prediction.sfc.block3".
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace relia::model::tensor_names {

// The network's modules (paper section 3.3).
inline constexpr std::string_view kRegressionSfc = "regression.sfc";
inline constexpr std::string_view kRegressionGru = "regression.gru";
inline constexpr std::string_view kUpsample = "regression.upsample";
inline constexpr std::string_view kPredictionSfc = "prediction.sfc";
inline constexpr std::string_view kPredictionGru = "prediction.gru";
inline constexpr std::string_view kExpand = "prediction.expand";
inline constexpr std::string_view kJointEmbedding = "transformer.joint_embedding";
inline constexpr std::string_view kTransformer = "transformer";
inline constexpr std::string_view kDecoderHidden = "decoder.hidden";
inline constexpr std::string_view kDecoderOut = "decoder.out";
// The contact head (optional): each foot's contact from its leg's tokens.
inline constexpr std::string_view kContactHidden = "contact.hidden";
inline constexpr std::string_view kContactOut = "contact.out";

// Parameters of a linear layer, a layer norm and a sparse FC.
inline constexpr std::string_view kWeight = "weight";
inline constexpr std::string_view kBias = "bias";
// Parameters of a GRU, as PyTorch names them.
inline constexpr std::string_view kWeightIh = "weight_ih";
inline constexpr std::string_view kWeightHh = "weight_hh";
inline constexpr std::string_view kBiasIh = "bias_ih";
inline constexpr std::string_view kBiasHh = "bias_hh";
// Sub-modules of a pre-norm encoder layer, and an encoder's final norm.
inline constexpr std::string_view kNorm1 = "norm1";
inline constexpr std::string_view kAttentionIn = "attention.in";  // q, k, v stacked
inline constexpr std::string_view kAttentionOut = "attention.out";
inline constexpr std::string_view kNorm2 = "norm2";
inline constexpr std::string_view kFfnIn = "ffn.in";
inline constexpr std::string_view kFfnOut = "ffn.out";
inline constexpr std::string_view kFinalNorm = "norm";

// MODULE.PART
inline std::string join(std::string_view module, std::string_view part)
{
    std::string name(module);
    name += '.';
    name += part;
    return name;
}
// MODULE.blockI: block I of a sparse FC.
inline std::string block(std::string_view module, std::size_t index)
{
    return join(module, "block" + std::to_string(index));
}
// ENCODER.layerL: encoder layer L.
inline std::string encoder_layer(std::string_view encoder, std::uint32_t layer)
{
    return join(encoder, "layer" + std::to_string(layer));
}

}  // namespace relia::model::tensor_names
