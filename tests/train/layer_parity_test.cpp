// SPDX-License-Identifier: Apache-2.0
// Every layer of the Eigen animator against libtorch's own operator on the
// same weights and inputs (the whole network's parity is parity_test.cpp).
#include "relia/model/layers/encoder_layer.hpp"
#include "relia/model/layers/gru.hpp"
#include "relia/model/layers/joint_decoder.hpp"
#include "relia/model/layers/layer_norm.hpp"
#include "relia/model/layers/linear.hpp"
#include "relia/model/layers/sparse_linear.hpp"
#include "relia/model/tensor_names.hpp"
#include "relia/train/torch_network.hpp"

#include "random_weights.hpp"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>

using namespace relia;
using namespace relia::model;
namespace names = relia::model::tensor_names;

namespace {

constexpr float kTolerance = 1e-5f;

// Every layer on every kernel path (relia/model/kernels.hpp); a path this CPU lacks is skipped.
class LayerParity : public ::testing::TestWithParam<KernelPath> {
protected:
    LayerParity() : weights_(relia::testing::random_weights(*find_config("tiny"), 3, 0.3f))
    {
        for (const Tensor& t : weights_.tensors) {
            std::vector<std::int64_t> dims(t.shape.begin(), t.shape.end());
            torch_[t.name] = torch::from_blob(const_cast<float*>(t.values.data()), dims).clone();
        }
    }

    void SetUp() override
    {
        if (!kernel_path_supported(path())) GTEST_SKIP() << "this CPU cannot run " << kernel_path_name(path());
    }
    static KernelPath path() { return GetParam(); }
    const torch::Tensor& p(const std::string& name) const { return torch_.at(name); }
    static torch::Tensor random(std::vector<std::int64_t> dims) { return torch::randn(dims); }
    static layers::Vector eigen_vector(const torch::Tensor& t)
    {
        return Eigen::Map<const layers::Vector>(t.contiguous().data_ptr<float>(), t.numel());
    }
    static layers::Matrix eigen_matrix(const torch::Tensor& t)
    {
        return Eigen::Map<const layers::Matrix>(t.contiguous().data_ptr<float>(), t.size(0), t.size(1));
    }
    static float max_difference(const float* eigen, const torch::Tensor& expected)
    {
        const torch::Tensor flat = expected.contiguous().flatten();
        float worst = 0;
        for (std::int64_t i = 0; i < flat.numel(); ++i)
            worst = std::max(worst, std::abs(eigen[i] - flat[i].item<float>()));
        return worst;
    }

    Weights weights_;
    std::map<std::string, torch::Tensor> torch_;
};

TEST_P(LayerParity, LinearIsTorchLinear)
{
    layers::Linear linear(weights_, names::kUpsample, {path()});
    const torch::Tensor x = random({linear.inputs()});
    layers::Vector out(linear.outputs());
    linear.apply(eigen_vector(x).data(), out.data());
    const torch::Tensor expected = torch::linear(x, p(names::join(names::kUpsample, names::kWeight)),
                                                 p(names::join(names::kUpsample, names::kBias)));
    EXPECT_LT(max_difference(out.data(), expected), kTolerance);

    const torch::Tensor rows = random({kJointCount, linear.inputs()});
    layers::Matrix rows_out(kJointCount, linear.outputs());
    linear.apply_rows(eigen_matrix(rows), rows_out);
    const torch::Tensor rows_expected = torch::linear(rows, p(names::join(names::kUpsample, names::kWeight)),
                                                      p(names::join(names::kUpsample, names::kBias)));
    EXPECT_LT(max_difference(rows_out.data(), rows_expected), kTolerance);
}

TEST_P(LayerParity, LayerNormIsTorchLayerNorm)
{
    const std::string module = names::join(names::kTransformer, names::kFinalNorm);
    layers::LayerNorm norm(weights_, module);
    const std::int64_t width = weights_.config.token_width();
    const torch::Tensor x = random({kJointCount, width}) * 3 + 1;
    layers::Matrix out(kJointCount, width);
    norm.apply_rows(eigen_matrix(x), out);
    const torch::Tensor expected = torch::layer_norm(x, {width}, p(names::join(module, names::kWeight)),
                                                     p(names::join(module, names::kBias)), layers::LayerNorm::kEpsilon);
    EXPECT_LT(max_difference(out.data(), expected), kTolerance);
}

TEST_P(LayerParity, GruIsTorchGruCellOverTime)
{
    constexpr int kSequences = 3;  // the trackers' GRU: three states stepped in one product
    layers::Gru gru(weights_, names::kRegressionGru, kSequences, {path()});
    const std::string m(names::kRegressionGru);
    for (int count : {1, kSequences}) {
        torch::Tensor h = torch::zeros({count, gru.hidden()});
        layers::Matrix state = layers::Matrix::Zero(count, gru.hidden());
        for (int step = 0; step < 5; ++step) {
            const torch::Tensor x = random({count, gru.inputs()});
            gru.step(eigen_matrix(x).data(), state.data(), count);
            h = torch::gru_cell(x, h, p(names::join(m, names::kWeightIh)), p(names::join(m, names::kWeightHh)),
                                p(names::join(m, names::kBiasIh)), p(names::join(m, names::kBiasHh)));
            EXPECT_LT(max_difference(state.data(), h), kTolerance) << count << " sequences, step " << step;
        }
    }
}

TEST_P(LayerParity, SparseLinearIsTheBlockDiagonalTorchLinear)
{
    const std::vector<SparseBlock> blocks = prediction_blocks(weights_.config);
    layers::SparseLinear sparse(weights_, names::kPredictionSfc, blocks);
    // The dense block-diagonal matrix the sparse FC stands for.
    torch::Tensor dense = torch::zeros({sparse.outputs(), kFeedbackFeatures});
    for (std::size_t i = 0; i < blocks.size(); ++i)
        dense.narrow(0, blocks[i].out_offset, blocks[i].out_size)
            .narrow(1, blocks[i].in_offset, blocks[i].in_size)
            .copy_(p(names::block(names::kPredictionSfc, i)));
    const torch::Tensor x = random({kFeedbackFeatures});
    layers::Vector out(sparse.outputs());
    sparse.apply(eigen_vector(x).data(), out.data());
    const torch::Tensor expected = torch::linear(x, dense, p(names::join(names::kPredictionSfc, names::kBias)));
    EXPECT_LT(max_difference(out.data(), expected), kTolerance);
}

TEST_P(LayerParity, EncoderLayerIsTheTorchEncoderLayer)
{
    const NetworkConfig& config = weights_.config;
    ASSERT_EQ(config.layers, 1u);
    const std::int64_t width = config.token_width();
    layers::EncoderLayer layer(weights_, names::encoder_layer(names::kTransformer, 0), static_cast<int>(config.heads),
                               kJointCount, {path()});
    layers::LayerNorm final_norm(weights_, names::join(names::kTransformer, names::kFinalNorm));
    const torch::Tensor x = random({1, kJointCount, width});
    layers::Matrix tokens = eigen_matrix(x.squeeze(0)), out(kJointCount, width);
    layer.apply(tokens);
    final_norm.apply_rows(tokens, out);
    const torch::Tensor expected = train::transformer_encoder(
        x, [&](const std::string& n) -> const torch::Tensor& { return p(n); }, std::string(names::kTransformer), 1,
        config.heads);
    EXPECT_LT(max_difference(out.data(), expected), 1e-4f);
}

TEST_P(LayerParity, JointDecoderIsTheTorchPerJointMlp)
{
    const NetworkConfig& config = weights_.config;
    const std::int64_t width = config.token_width();
    layers::JointDecoder decoder(weights_, static_cast<int>(config.width), static_cast<int>(width), {path()});
    const torch::Tensor z = random({kJointCount, width});
    Decoded out;
    decoder.apply(eigen_matrix(z), out);
    const torch::Tensor hidden =
        torch::relu(torch::einsum("ji,joi->jo", {z, p(names::join(names::kDecoderHidden, names::kWeight))}) +
                    p(names::join(names::kDecoderHidden, names::kBias)));
    const torch::Tensor expected =
        torch::einsum("ji,joi->jo", {hidden, p(names::join(names::kDecoderOut, names::kWeight))}) +
        p(names::join(names::kDecoderOut, names::kBias));
    EXPECT_LT(max_difference(out.data(), expected), kTolerance);
}

INSTANTIATE_TEST_SUITE_P(Paths, LayerParity, ::testing::ValuesIn(kKernelPaths),
                         [](const auto& info) { return std::string(kernel_path_name(info.param)); });

}  // namespace
