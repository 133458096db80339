// SPDX-License-Identifier: Apache-2.0
// The dense layers' matrix products, one kernel per instruction set, picked
// at load time: the same binary runs on any x86-64 and uses AVX2 or AVX-512
// where the CPU has them (model/src/kernels/).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace relia::model {

enum class KernelPath : std::uint8_t {
    Portable,  // SSE2, every x86-64
    Avx2,      // AVX2 and FMA
    Avx512,    // AVX-512 F
};
inline constexpr std::array<KernelPath, 3> kKernelPaths = {KernelPath::Portable, KernelPath::Avx2, KernelPath::Avx512};

std::string_view kernel_path_name(KernelPath path);  // "portable", "avx2", "avx512"
bool kernel_path_supported(KernelPath path);         // this CPU can run it
std::vector<KernelPath> supported_kernel_paths();
KernelPath best_kernel_path();  // the widest this CPU runs

// How the dense layers' weights are stored. Half precision (IEEE binary16,
// widened to float in registers; products and sums stay float) halves the
// bytes each frame streams from memory; the AVX2 and AVX-512 paths have it,
// the portable path keeps float.
enum class WeightPrecision : std::uint8_t { Float32, Float16 };
std::string_view weight_precision_name(WeightPrecision precision);  // "fp32", "fp16"

struct KernelChoice {
    KernelPath path = best_kernel_path();
    WeightPrecision weights = WeightPrecision::Float32;

    // Float16 on the portable path, or on a CPU without F16C, falls back to Float32.
    WeightPrecision effective_weights() const;
    std::string describe() const;  // "avx512, fp32 weights"
};

// What becomes of each result value v = b + W x.
enum class Epilogue : std::uint8_t {
    Store,       // out = v
    Relu,        // out = max(v, 0)
    Accumulate,  // out += v: a residual connection
};

// A weight matrix W [outputs, depth] (row-major, PyTorch's [out, in]) and its
// bias, laid out once in the order the chosen kernel reads them.
class PackedLinear {
public:
    PackedLinear() = default;
    PackedLinear(const float* weights, const float* bias, int outputs, int depth, KernelChoice choice);

    // Float weights that change every frame (attention's keys and values):
    // `outputs` x `depth`, no bias, filled by load() or load_transposed().
    static PackedLinear for_activations(int outputs, int depth, KernelPath path);
    // Lays out W[o][k] = source[o * stride + k] (a row per output). Allocates nothing.
    void load(const float* source, int stride);
    // Lays out W[o][k] = source[k * stride + o] (a row per input). Allocates nothing.
    void load_transposed(const float* source, int stride);

    int outputs() const { return outputs_; }
    int depth() const { return depth_; }

    // For each of `rows` rows: out[r * out_stride + o] from in[r * in_stride + k].
    // Allocates nothing.
    void apply(const float* in, int rows, int in_stride, float* out, int out_stride,
               Epilogue epilogue = Epilogue::Store) const;

private:
    static constexpr int kPanelWidth = 16;
    struct alignas(64) PanelRow {
        float values[kPanelWidth];
    };
    struct alignas(32) HalfPanelRow {
        std::uint16_t values[kPanelWidth];
    };
    using GemmFunction = void (*)(const float*, int, int, const float*, const float*, int, int, float*, int, int);
    using GemmHalfFunction = void (*)(const float*, int, int, const std::uint16_t*, const float*, int, int, float*, int,
                                      int);

    int outputs_ = 0, depth_ = 0;
    GemmFunction gemm_ = nullptr;           // float weights, or
    GemmHalfFunction gemm_half_ = nullptr;  // half-precision ones
    std::vector<PanelRow> panels_;          // panel p, input k: row p * depth + k
    std::vector<HalfPanelRow> half_panels_;
    std::vector<PanelRow> bias_;  // padded to whole panels
};

}  // namespace relia::model
