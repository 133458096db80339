// SPDX-License-Identifier: Apache-2.0
#include "relia/model/network_config.hpp"

#include "relia/model/tensor_names.hpp"

#include <span>

namespace relia::model {
namespace {

const std::array<NetworkConfig, 4> kConfigs = {{
    {"paper", 3, 256, 4, 8, 1024},
    {"default", 3, 64, 2, 4, 256},
    {"default-pelvis", 4, 64, 2, 4, 256},
    {"tiny", 3, 16, 1, 2, 32},
}};

// The sparse FCs' input groups: a tracker's 18 features (features.hpp), and
// the four groups of the feedback (FeedbackLayout).
constexpr std::uint32_t kTrackerGroups[4] = {6, 6, 3, 3};
constexpr std::uint32_t kFeedbackGroups[4] = {FeedbackLayout::kRotationVelocities - FeedbackLayout::kRotations,
                                              FeedbackLayout::kPositions - FeedbackLayout::kRotationVelocities,
                                              FeedbackLayout::kPositionVelocities - FeedbackLayout::kPositions,
                                              FeedbackLayout::kSize - FeedbackLayout::kPositionVelocities};

}  // namespace

const NetworkConfig* find_config(std::string_view name)
{
    for (const NetworkConfig& c : kConfigs)
        if (c.name == name) return &c;
    return nullptr;
}

std::vector<std::string_view> config_names()
{
    std::vector<std::string_view> names;
    for (const NetworkConfig& c : kConfigs) names.push_back(c.name);
    return names;
}

std::size_t TensorSpec::size() const
{
    std::size_t n = 1;
    for (auto d : shape) n *= d;
    return n;
}

namespace {

// One block per input group, each to d/4 outputs, laid out back to back;
// `repeat` copies of the group list (one per tracker for the regression path).
std::vector<SparseBlock> quarter_blocks(const NetworkConfig& config, std::span<const std::uint32_t> groups,
                                        std::uint32_t repeat)
{
    std::vector<SparseBlock> blocks;
    const std::uint32_t quarter = config.width / 4;
    std::uint32_t in = 0, out = 0;
    for (std::uint32_t r = 0; r < repeat; ++r)
        for (std::uint32_t g : groups) {
            blocks.push_back({in, g, out, quarter});
            in += g;
            out += quarter;
        }
    return blocks;
}

}  // namespace

std::vector<SparseBlock> regression_blocks(const NetworkConfig& config)
{
    return quarter_blocks(config, kTrackerGroups, config.trackers);
}

std::vector<SparseBlock> prediction_blocks(const NetworkConfig& config)
{
    return quarter_blocks(config, kFeedbackGroups, 1);
}

void append_encoder_layout(std::vector<TensorSpec>& specs, const std::string& prefix, std::uint32_t layers,
                           std::uint32_t width, std::uint32_t ffn_width)
{
    namespace names = tensor_names;
    const auto linear = [&](const std::string& module, std::uint32_t in, std::uint32_t out) {
        specs.push_back({names::join(module, names::kWeight), {out, in}});
        specs.push_back({names::join(module, names::kBias), {out}});
    };
    const auto norm = [&](const std::string& module) {
        specs.push_back({names::join(module, names::kWeight), {width}});
        specs.push_back({names::join(module, names::kBias), {width}});
    };
    for (std::uint32_t l = 0; l < layers; ++l) {
        const std::string layer = names::encoder_layer(prefix, l);
        norm(names::join(layer, names::kNorm1));
        linear(names::join(layer, names::kAttentionIn), width, 3 * width);  // q, k, v stacked
        linear(names::join(layer, names::kAttentionOut), width, width);
        norm(names::join(layer, names::kNorm2));
        linear(names::join(layer, names::kFfnIn), width, ffn_width);
        linear(names::join(layer, names::kFfnOut), ffn_width, width);
    }
    norm(names::join(prefix, names::kFinalNorm));
}

std::vector<TensorSpec> weight_layout(const NetworkConfig& c, bool contact_head)
{
    namespace names = tensor_names;
    const std::uint32_t d = c.width, w = c.token_width(), t = c.trackers;
    constexpr std::uint32_t joints = kJointCount;
    std::vector<TensorSpec> specs;
    const auto add = [&](std::string name, std::vector<std::uint32_t> shape) {
        specs.push_back({std::move(name), std::move(shape)});
    };
    const auto sparse = [&](std::string_view module, const std::vector<SparseBlock>& blocks, std::uint32_t out) {
        for (std::size_t i = 0; i < blocks.size(); ++i)
            add(names::block(module, i), {blocks[i].out_size, blocks[i].in_size});
        add(names::join(module, names::kBias), {out});
    };
    const auto gru = [&](std::string_view module, std::uint32_t in, std::uint32_t hidden) {
        add(names::join(module, names::kWeightIh), {3 * hidden, in});  // gates r, z, n as in PyTorch
        add(names::join(module, names::kWeightHh), {3 * hidden, hidden});
        add(names::join(module, names::kBiasIh), {3 * hidden});
        add(names::join(module, names::kBiasHh), {3 * hidden});
    };
    const auto linear = [&](std::string_view module, std::uint32_t in, std::uint32_t out) {
        add(names::join(module, names::kWeight), {out, in});
        add(names::join(module, names::kBias), {out});
    };
    sparse(names::kRegressionSfc, regression_blocks(c), t * d);
    gru(names::kRegressionGru, d + 1, d);  // a tracker token and its validity
    linear(names::kUpsample, t * d, joints * d);
    sparse(names::kPredictionSfc, prediction_blocks(c), d);
    gru(names::kPredictionGru, d, d);
    linear(names::kExpand, d, joints * d);
    add(std::string(names::kJointEmbedding), {joints, w});
    append_encoder_layout(specs, std::string(names::kTransformer), c.layers, w, c.ffn_width);
    add(names::join(names::kDecoderHidden, names::kWeight), {joints, d, w});  // per joint [out, in]
    add(names::join(names::kDecoderHidden, names::kBias), {joints, d});
    add(names::join(names::kDecoderOut, names::kWeight), {joints, kDecodedPerJoint, d});
    add(names::join(names::kDecoderOut, names::kBias), {joints, kDecodedPerJoint});
    if (contact_head)
        for (TensorSpec& spec : contact_layout(c)) specs.push_back(std::move(spec));
    return specs;
}

std::vector<TensorSpec> contact_layout(const NetworkConfig& c)
{
    namespace names = tensor_names;
    constexpr std::uint32_t feet = kContactTokens.size(), h = kContactHiddenWidth;
    const std::uint32_t in = kContactTokens[0].size() * c.token_width();
    return {{names::join(names::kContactHidden, names::kWeight), {feet, h, in}},
            {names::join(names::kContactHidden, names::kBias), {feet, h}},
            {names::join(names::kContactOut, names::kWeight), {feet, 1, h}},
            {names::join(names::kContactOut, names::kBias), {feet, 1}}};
}

}  // namespace relia::model
