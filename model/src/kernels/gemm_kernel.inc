// The body of gemm(), included by one file per instruction set with
// RELIA_KERNEL_NAMESPACE (the namespace to define it in), RELIA_KERNEL_LANES
// (floats per vector register) and RELIA_KERNEL_ROWS (rows per block: as many
// accumulators as the registers hold) defined. GCC's vector extension writes
// the kernel once; a 16-float panel row is 16 / LANES registers. No header
// with inline functions may be included here (see gemm.hpp).
#include "gemm.hpp"

namespace relia::model::kernels::RELIA_KERNEL_NAMESPACE {
namespace {

constexpr int kLanes = RELIA_KERNEL_LANES;
constexpr int kParts = kPanelWidth / kLanes;  // registers per panel row
typedef float Vec __attribute__((vector_size(kLanes * sizeof(float))));
typedef int VecMask __attribute__((vector_size(kLanes * sizeof(int))));

inline Vec load(const float* p)
{
    Vec v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
}

// The result row of one panel: bias, ReLU, residual, then stored to its valid lanes.
inline void finish(const Vec (&acc)[kParts], const float* bias, float* c, int lanes, int flags)
{
    float values[kPanelWidth];
    for (int p = 0; p < kParts; ++p) {
        Vec v = acc[p] + load(bias + p * kLanes);
        if (flags & kRelu) {
            const Vec zero = {};
            v = (Vec)((VecMask)v & (v > zero));
        }
        __builtin_memcpy(values + p * kLanes, &v, sizeof v);
    }
    if (flags & kAccumulate)
        for (int i = 0; i < lanes; ++i) c[i] += values[i];
    else
        for (int i = 0; i < lanes; ++i) c[i] = values[i];
}

// One block of ROWS rows against one panel.
template <int ROWS>
inline void block(const float* a, int lda, const float* panel, const float* bias, int depth, float* c, int ldc,
                  int lanes, int flags)
{
    if constexpr (ROWS == 1) {
        // A single row (a vector): four chains over k hide the FMA latency.
        constexpr int kChains = 4;
        Vec acc[kChains][kParts] = {};
        int k = 0;
        for (; k + kChains <= depth; k += kChains)
#pragma GCC unroll 4
            for (int u = 0; u < kChains; ++u)
#pragma GCC unroll 4
                for (int p = 0; p < kParts; ++p)
                    acc[u][p] += load(panel + (k + u) * kPanelWidth + p * kLanes) * a[k + u];
        for (; k < depth; ++k)
#pragma GCC unroll 4
            for (int p = 0; p < kParts; ++p) acc[0][p] += load(panel + k * kPanelWidth + p * kLanes) * a[k];
        for (int p = 0; p < kParts; ++p) acc[0][p] = (acc[0][p] + acc[1][p]) + (acc[2][p] + acc[3][p]);
        finish(acc[0], bias, c, lanes, flags);
    } else {
        Vec acc[ROWS][kParts] = {};
        for (int k = 0; k < depth; ++k) {
            Vec w[kParts];
#pragma GCC unroll 4
            for (int p = 0; p < kParts; ++p) w[p] = load(panel + k * kPanelWidth + p * kLanes);
#pragma GCC unroll 16
            for (int r = 0; r < ROWS; ++r) {
                const float x = a[r * lda + k];
#pragma GCC unroll 4
                for (int p = 0; p < kParts; ++p) acc[r][p] += w[p] * x;
            }
        }
#pragma GCC unroll 16
        for (int r = 0; r < ROWS; ++r) finish(acc[r], bias, c + r * ldc, lanes, flags);
    }
}

// The last rows % RELIA_KERNEL_ROWS rows: a block of each possible size.
template <int ROWS>
inline void tail(int rows, const float* a, int lda, const float* panel, const float* bias, int depth, float* c,
                 int ldc, int lanes, int flags)
{
    if constexpr (ROWS > 0) {
        if (rows == ROWS) return block<ROWS>(a, lda, panel, bias, depth, c, ldc, lanes, flags);
        tail<ROWS - 1>(rows, a, lda, panel, bias, depth, c, ldc, lanes, flags);
    }
}

}  // namespace

void gemm(const float* a, int rows, int lda, const float* panels, const float* bias, int depth, int outputs, float* c,
          int ldc, int flags)
{
    constexpr int kRows = RELIA_KERNEL_ROWS;
    for (int first = 0; first < outputs; first += kPanelWidth) {
        const float* panel = panels + first * depth;
        const int lanes = outputs - first < kPanelWidth ? outputs - first : kPanelWidth;
        int r = 0;
        for (; r + kRows <= rows; r += kRows)
            block<kRows>(a + r * lda, lda, panel, bias + first, depth, c + r * ldc + first, ldc, lanes, flags);
        tail<kRows - 1>(rows - r, a + r * lda, lda, panel, bias + first, depth, c + r * ldc + first, ldc, lanes,
                        flags);
    }
}

}  // namespace relia::model::kernels::RELIA_KERNEL_NAMESPACE
