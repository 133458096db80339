#include "relia/model/network_config.hpp"

#include <span>


namespace relia::model {
namespace {

const std::array<NetworkConfig, 3> kConfigs = {{
    {"paper", 3, 256, 4, 8, 1024},
    {"default", 3, 64, 2, 4, 256},
    {"tiny", 3, 16, 1, 2, 32},
}};

constexpr std::uint32_t kTrackerGroups[4] = {6, 6, 3, 3};
constexpr std::uint32_t kFeedbackGroups[4] = {22 * 6, 22 * 6, 22 * 3, 22 * 3};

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
    const auto add = [&](const std::string& name, std::vector<std::uint32_t> shape) { specs.push_back({name, shape}); };
    for (std::uint32_t l = 0; l < layers; ++l) {
        const std::string p = prefix + ".layer" + std::to_string(l);
        add(p + ".norm1.weight", {width});
        add(p + ".norm1.bias", {width});
        add(p + ".attention.in.weight", {3 * width, width});  // q, k, v stacked
        add(p + ".attention.in.bias", {3 * width});
        add(p + ".attention.out.weight", {width, width});
        add(p + ".attention.out.bias", {width});
        add(p + ".norm2.weight", {width});
        add(p + ".norm2.bias", {width});
        add(p + ".ffn.in.weight", {ffn_width, width});
        add(p + ".ffn.in.bias", {ffn_width});
        add(p + ".ffn.out.weight", {width, ffn_width});
        add(p + ".ffn.out.bias", {width});
    }
    add(prefix + ".norm.weight", {width});
    add(prefix + ".norm.bias", {width});
}

std::vector<TensorSpec> weight_layout(const NetworkConfig& c)
{
    const std::uint32_t d = c.width, w = c.token_width(), t = c.trackers;
    std::vector<TensorSpec> specs;
    const auto add = [&](std::string name, std::vector<std::uint32_t> shape) {
        specs.push_back({std::move(name), std::move(shape)});
    };
    const auto sparse = [&](const std::string& prefix, const std::vector<SparseBlock>& blocks, std::uint32_t out) {
        for (std::size_t i = 0; i < blocks.size(); ++i)
            add(prefix + ".block" + std::to_string(i), {blocks[i].out_size, blocks[i].in_size});
        add(prefix + ".bias", {out});
    };
    const auto gru = [&](const std::string& prefix, std::uint32_t in, std::uint32_t hidden) {
        add(prefix + ".weight_ih", {3 * hidden, in});  // gates r, z, n as in PyTorch
        add(prefix + ".weight_hh", {3 * hidden, hidden});
        add(prefix + ".bias_ih", {3 * hidden});
        add(prefix + ".bias_hh", {3 * hidden});
    };
    const auto linear = [&](const std::string& prefix, std::uint32_t in, std::uint32_t out) {
        add(prefix + ".weight", {out, in});
        add(prefix + ".bias", {out});
    };
    sparse("regression.sfc", regression_blocks(c), t * d);
    gru("regression.gru", d + 1, d);
    linear("regression.upsample", t * d, 22 * d);
    sparse("prediction.sfc", prediction_blocks(c), d);
    gru("prediction.gru", d, d);
    linear("prediction.expand", d, 22 * d);
    add("transformer.joint_embedding", {22, w});
    append_encoder_layout(specs, "transformer", c.layers, w, c.ffn_width);
    add("decoder.hidden.weight", {22, d, w});  // per joint [out, in]
    add("decoder.hidden.bias", {22, d});
    add("decoder.out.weight", {22, kDecodedPerJoint, d});
    add("decoder.out.bias", {22, kDecodedPerJoint});
    return specs;
}

}  // namespace relia::model
