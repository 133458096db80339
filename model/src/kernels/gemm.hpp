// SPDX-License-Identifier: Apache-2.0
// The matrix-product kernel behind every dense layer, built once per
// instruction set (gemm_portable.cpp, gemm_avx2.cpp, gemm_avx512.cpp compile
// gemm_kernel.inc with their own flags, each in its own namespace) and picked
// at load time (relia/model/kernels.hpp). This header holds declarations only:
// an inline function here, compiled with AVX-512 flags in one object, could
// be the copy the linker keeps for a CPU without it.
#pragma once

namespace relia::model::kernels {

// Weights are packed in panels of this many outputs: panel p holds, for each
// input k, the weights of outputs 16 p .. 16 p + 15 side by side (zero past
// the last output), so the kernel reads each panel front to back once per
// block of rows.
inline constexpr int kPanelWidth = 16;

// What happens to each result value v = bias + sum_k a[r][k] w[o][k].
enum GemmFlags : int {
    kStore = 0,       // c = v
    kRelu = 1,        // v = max(v, 0) first
    kAccumulate = 2,  // c += v (a residual connection)
};

// IEEE binary16 bits: weights stored at half precision, widened to float in
// registers (F16C); the products and sums stay float.
using Half = unsigned short;

// c[r * ldc + o] for r < rows, o < outputs, from a[r * lda + k], k < depth,
// the packed panels and the bias (padded to whole panels). No allocation.
using GemmFunction = void (*)(const float* a, int rows, int lda, const float* panels, const float* bias, int depth,
                              int outputs, float* c, int ldc, int flags);
using GemmHalfFunction = void (*)(const float* a, int rows, int lda, const Half* panels, const float* bias, int depth,
                                  int outputs, float* c, int ldc, int flags);
// `count` floats to half precision, rounded to nearest even.
using ToHalfFunction = void (*)(const float* in, Half* out, int count);

namespace portable {
void gemm(const float* a, int rows, int lda, const float* panels, const float* bias, int depth, int outputs, float* c,
          int ldc, int flags);
}
namespace avx2 {
void gemm(const float* a, int rows, int lda, const float* panels, const float* bias, int depth, int outputs, float* c,
          int ldc, int flags);
void gemm_half(const float* a, int rows, int lda, const Half* panels, const float* bias, int depth, int outputs,
               float* c, int ldc, int flags);
void to_half(const float* in, Half* out, int count);
}  // namespace avx2
namespace avx512 {
void gemm(const float* a, int rows, int lda, const float* panels, const float* bias, int depth, int outputs, float* c,
          int ldc, int flags);
void gemm_half(const float* a, int rows, int lda, const Half* panels, const float* bias, int depth, int outputs,
               float* c, int ldc, int flags);
void to_half(const float* in, Half* out, int count);
}  // namespace avx512

}  // namespace relia::model::kernels
