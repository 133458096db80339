// SPDX-License-Identifier: Apache-2.0
// Every kernel path's matrix product against the plain definition, on shapes
// that exercise every row-block size, partial panels and each epilogue.
#include "relia/model/kernels.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace relia::model;

namespace {

struct Shape {
    int rows, depth, outputs;
};

// Rows 1..25 cover every block size of every path (2, 6 and 11 rows a block)
// and their tails; outputs 9, 17 and 40 end in a partial panel.
const Shape kShapes[] = {{1, 7, 9},   {1, 129, 40}, {2, 16, 16}, {3, 65, 192},   {5, 33, 17},
                         {6, 64, 48}, {11, 40, 33}, {12, 8, 9},  {22, 128, 384}, {25, 31, 40}};

class Kernels : public ::testing::TestWithParam<KernelChoice> {};

// Half-precision weights round each weight to 11 significant bits: the result
// may be off by at most 2^-11 of the sum of |w a|.
constexpr double kHalfRounding = 1.0 / 2048.0;

TEST_P(Kernels, MatchThePlainProductOnEveryShapeAndEpilogue)
{
    const KernelChoice choice = GetParam();
    if (!kernel_path_supported(choice.path)) GTEST_SKIP() << "this CPU cannot run " << choice.describe();
    const bool half = choice.effective_weights() == WeightPrecision::Float16;
    std::mt19937 rng(7);
    std::normal_distribution<float> normal;
    for (const Shape& s : kShapes) {
        std::vector<float> w(static_cast<std::size_t>(s.outputs) * s.depth), b(s.outputs);
        const int in_stride = s.depth + 3, out_stride = s.outputs + 5;  // strides wider than the rows
        std::vector<float> in(static_cast<std::size_t>(s.rows) * in_stride);
        for (float& v : w) v = normal(rng);
        for (float& v : b) v = normal(rng);
        for (float& v : in) v = normal(rng);
        const PackedLinear packed(w.data(), b.data(), s.outputs, s.depth, choice);
        for (Epilogue epilogue : {Epilogue::Store, Epilogue::Relu, Epilogue::Accumulate}) {
            std::vector<float> out(static_cast<std::size_t>(s.rows) * out_stride, 0.5f);
            packed.apply(in.data(), s.rows, in_stride, out.data(), out_stride, epilogue);
            for (int r = 0; r < s.rows; ++r)
                for (int o = 0; o < out_stride; ++o) {
                    const float got = out[static_cast<std::size_t>(r) * out_stride + o];
                    if (o >= s.outputs) {  // past the last output: untouched
                        ASSERT_EQ(got, 0.5f) << "row " << r << ", column " << o;
                        continue;
                    }
                    double v = b[o], magnitude = 0;
                    for (int k = 0; k < s.depth; ++k) {
                        const double term = double(w[static_cast<std::size_t>(o) * s.depth + k]) *
                                            in[static_cast<std::size_t>(r) * in_stride + k];
                        v += term;
                        magnitude += std::abs(term);
                    }
                    if (epilogue == Epilogue::Relu) v = std::max(v, 0.0);
                    if (epilogue == Epilogue::Accumulate) v += 0.5;
                    const double tolerance =
                        1e-5 * (1 + std::sqrt(double(s.depth)) * 4) + (half ? kHalfRounding * magnitude : 0.0);
                    ASSERT_NEAR(got, v, tolerance)
                        << choice.describe() << ", " << s.rows << " x " << s.depth << " x " << s.outputs << ", row "
                        << r << ", output " << o << ", epilogue " << static_cast<int>(epilogue);
                }
        }
    }
}

std::vector<KernelChoice> every_choice()
{
    std::vector<KernelChoice> choices;
    for (KernelPath path : kKernelPaths)
        for (WeightPrecision precision : {WeightPrecision::Float32, WeightPrecision::Float16})
            if (KernelChoice{path, precision}.effective_weights() == precision) choices.push_back({path, precision});
    return choices;
}

INSTANTIATE_TEST_SUITE_P(Paths, Kernels, ::testing::ValuesIn(every_choice()), [](const auto& info) {
    return std::string(kernel_path_name(info.param.path)) + "_" +
           std::string(weight_precision_name(info.param.weights));
});

TEST(Kernels, HalfPrecisionWeightsAreStoredAtHalfTheBytesOnlyWhereThePathHasThem)
{
    EXPECT_EQ((KernelChoice{KernelPath::Portable, WeightPrecision::Float16}.effective_weights()),
              WeightPrecision::Float32);
    EXPECT_EQ((KernelChoice{KernelPath::Avx2, WeightPrecision::Float16}.effective_weights()), WeightPrecision::Float16);
    EXPECT_EQ((KernelChoice{KernelPath::Avx512, WeightPrecision::Float16}.describe()), "avx512, fp16 weights");
    // 1 + 2^-12 has no binary16 form: half-precision weights store 1.
    const float weight = 1.0f + 1.0f / 4096.0f, bias = 0.0f, in = 1.0f;
    for (KernelPath path : supported_kernel_paths()) {
        float fp32 = 0, fp16 = 0;
        PackedLinear(&weight, &bias, 1, 1, {path, WeightPrecision::Float32}).apply(&in, 1, 1, &fp32, 1);
        PackedLinear(&weight, &bias, 1, 1, {path, WeightPrecision::Float16}).apply(&in, 1, 1, &fp16, 1);
        EXPECT_EQ(fp32, weight) << kernel_path_name(path);
        EXPECT_EQ(fp16, path == KernelPath::Portable ? weight : 1.0f) << kernel_path_name(path);
    }
}

TEST(Kernels, ActivationWeightsLoadByRowsOrByColumnsInPlace)
{
    // Attention's keys (a row per output) and values (a row per input), 22 tokens, a head of 20.
    constexpr int kTokens = 22, kWidth = 20, kStride = 70;
    std::mt19937 rng(3);
    std::normal_distribution<float> normal;
    std::vector<float> source(kTokens * kStride), in(kTokens * kTokens);
    for (float& v : source) v = normal(rng);
    for (float& v : in) v = normal(rng);
    for (KernelPath path : supported_kernel_paths()) {
        PackedLinear keys = PackedLinear::for_activations(kTokens, kWidth, path);
        PackedLinear values = PackedLinear::for_activations(kWidth, kTokens, path);
        for (int round = 0; round < 2; ++round) {  // loading again replaces the weights
            const float* rows = source.data() + round * 7;
            keys.load(rows, kStride);
            values.load_transposed(rows, kStride);
            std::vector<float> scores(kTokens * kTokens), sums(kTokens * kWidth);
            keys.apply(in.data(), kTokens, kTokens, scores.data(), kTokens);  // in: kTokens rows of kWidth used
            values.apply(in.data(), kTokens, kTokens, sums.data(), kWidth);
            for (int r = 0; r < kTokens; ++r) {
                for (int o = 0; o < kTokens; ++o) {
                    double v = 0;
                    for (int k = 0; k < kWidth; ++k) v += double(rows[o * kStride + k]) * in[r * kTokens + k];
                    ASSERT_NEAR(scores[r * kTokens + o], v, 1e-4)
                        << kernel_path_name(path) << " keys " << r << "," << o;
                }
                for (int o = 0; o < kWidth; ++o) {
                    double v = 0;
                    for (int k = 0; k < kTokens; ++k) v += double(rows[k * kStride + o]) * in[r * kTokens + k];
                    ASSERT_NEAR(sums[r * kWidth + o], v, 1e-4) << kernel_path_name(path) << " values " << r << "," << o;
                }
            }
        }
    }
}

TEST(Kernels, ThePortablePathRunsEverywhereAndTheBestIsSupported)
{
    EXPECT_TRUE(kernel_path_supported(KernelPath::Portable));
    EXPECT_EQ(supported_kernel_paths().front(), KernelPath::Portable);
    EXPECT_TRUE(kernel_path_supported(best_kernel_path()));
    EXPECT_EQ(best_kernel_path(), supported_kernel_paths().back());
}

}  // namespace
