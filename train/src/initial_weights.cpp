// SPDX-License-Identifier: Apache-2.0
#include "relia/train/initial_weights.hpp"

#include "relia/model/tensor_names.hpp"

#include <algorithm>

namespace relia::train {
namespace {

std::string describe(const model::NetworkConfig& c)
{
    return "\"" + c.name + "\" (" + std::to_string(c.trackers) + " trackers, width " + std::to_string(c.width) + ", " +
           std::to_string(c.layers) + " layers, " + std::to_string(c.heads) + " heads, ffn " +
           std::to_string(c.ffn_width) + ")";
}

bool adds_one_tracker(const model::NetworkConfig& from, const model::NetworkConfig& to)
{
    return to.trackers == from.trackers + 1 && to.width == from.width && to.layers == from.layers &&
           to.heads == from.heads && to.ffn_width == from.ffn_width;
}

}  // namespace

Result<model::Weights> initial_weights_for(const model::Weights& weights, const model::NetworkConfig& target)
{
    if (weights.config == target) return weights;
    if (!adds_one_tracker(weights.config, target))
        return Error{"weights of config " + describe(weights.config) + " cannot start a run of " + describe(target) +
                     ": a run starts from its own config, or from the same network with one tracker fewer"};
    namespace names = model::tensor_names;
    const std::uint32_t d = target.width, old_trackers = weights.config.trackers;
    const std::size_t blocks_per_tracker = model::regression_blocks(weights.config).size() / old_trackers;
    const std::string sfc_bias = names::join(names::kRegressionSfc, names::kBias),
                      upsample = names::join(names::kUpsample, names::kWeight);
    model::Weights grown{target, {}};
    for (const model::TensorSpec& spec : model::weight_layout(target)) {
        model::Tensor tensor{spec.name, spec.shape, std::vector<float>(spec.size(), 0.0f)};
        if (const model::Tensor* same = weights.find(spec.name); same && same->shape == spec.shape) {
            tensor.values = same->values;
        } else if (spec.name == sfc_bias) {  // the new tracker's outputs: the head's bias
            const model::Tensor& old = *weights.find(spec.name);
            std::copy(old.values.begin(), old.values.end(), tensor.values.begin());
            std::copy_n(old.values.begin(), d, tensor.values.begin() + old.values.size());
        } else if (spec.name == upsample) {  // [22 d, T d]: the old columns, the new tracker's at zero
            const model::Tensor& old = *weights.find(spec.name);
            const std::size_t rows = spec.shape[0], old_columns = old.shape[1], columns = spec.shape[1];
            for (std::size_t r = 0; r < rows; ++r)
                std::copy_n(old.values.begin() + r * old_columns, old_columns, tensor.values.begin() + r * columns);
        } else {  // a sparse-FC block of the new tracker: the head's block of the same group
            const std::size_t blocks = model::regression_blocks(target).size();
            std::size_t index = 0;
            while (index < blocks && names::block(names::kRegressionSfc, index) != spec.name) ++index;
            const model::Tensor* head =
                index < blocks ? weights.find(names::block(names::kRegressionSfc, index % blocks_per_tracker))
                               : nullptr;
            if (!head || head->shape != spec.shape)
                return Error{"cannot grow " + describe(weights.config) + " into " + describe(target) + ": tensor " +
                             spec.name + " has no counterpart"};
            tensor.values = head->values;
        }
        grown.tensors.push_back(std::move(tensor));
    }
    return grown;
}

}  // namespace relia::train
