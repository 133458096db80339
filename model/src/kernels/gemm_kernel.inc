// The body of gemm(), included by one file per instruction set with
// RELIA_KERNEL_NAMESPACE (the namespace to define it in), RELIA_KERNEL_LANES
// (floats per vector register) and RELIA_KERNEL_ROWS (rows per block: as many
// accumulators as the registers hold) defined. GCC's vector extension writes
// the kernel once; a 16-float panel row is 16 / LANES registers. With
// RELIA_KERNEL_HALF defined, the half-precision-weight variant is built too,
// on F16C's conversion. No header with out-of-line inline functions may be
// included here (see gemm.hpp); the intrinsics are always inlined.
#include "gemm.hpp"

#ifdef RELIA_KERNEL_HALF
#include <immintrin.h>
#endif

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

#ifdef RELIA_KERNEL_HALF
inline Vec load(const Half* p)
{
#if RELIA_KERNEL_LANES == 16
    return (Vec)_mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
#elif RELIA_KERNEL_LANES == 8
    return (Vec)_mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
#else
#error "half-precision weights need 8 or 16 lanes"
#endif
}
#endif

// The result row of one panel: bias, ReLU, residual, then stored to its
// valid lanes (whole registers unless the panel is the last, partial one).
inline void finish(Vec (&acc)[kParts], const float* bias, float* c, int lanes, int flags)
{
    for (int p = 0; p < kParts; ++p) {
        acc[p] += load(bias + p * kLanes);
        if (flags & kRelu) {
            const Vec zero = {};
            acc[p] = (Vec)((VecMask)acc[p] & (acc[p] > zero));
        }
    }
    if (lanes == kPanelWidth) {
        for (int p = 0; p < kParts; ++p) {
            Vec v = acc[p];
            if (flags & kAccumulate) v += load(c + p * kLanes);
            __builtin_memcpy(c + p * kLanes, &v, sizeof v);
        }
        return;
    }
    float values[kPanelWidth];
    __builtin_memcpy(values, acc, sizeof values);
    if (flags & kAccumulate)
        for (int i = 0; i < lanes; ++i) c[i] += values[i];
    else
        for (int i = 0; i < lanes; ++i) c[i] = values[i];
}

// One block of ROWS rows against one panel of weights of type W.
template <int ROWS, typename W>
inline void block(const float* a, int lda, const W* panel, const float* bias, int depth, float* c, int ldc, int lanes,
                  int flags)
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
template <int ROWS, typename W>
inline void tail(int rows, const float* a, int lda, const W* panel, const float* bias, int depth, float* c, int ldc,
                 int lanes, int flags)
{
    if constexpr (ROWS > 0) {
        if (rows == ROWS) return block<ROWS>(a, lda, panel, bias, depth, c, ldc, lanes, flags);
        tail<ROWS - 1>(rows, a, lda, panel, bias, depth, c, ldc, lanes, flags);
    }
}

template <typename W>
void multiply(const float* a, int rows, int lda, const W* panels, const float* bias, int depth, int outputs, float* c,
              int ldc, int flags)
{
    constexpr int kRows = RELIA_KERNEL_ROWS;
    for (int first = 0; first < outputs; first += kPanelWidth) {
        const W* panel = panels + first * depth;
        const int lanes = outputs - first < kPanelWidth ? outputs - first : kPanelWidth;
        int r = 0;
        for (; r + kRows <= rows; r += kRows)
            block<kRows>(a + r * lda, lda, panel, bias + first, depth, c + r * ldc + first, ldc, lanes, flags);
        tail<kRows - 1>(rows - r, a + r * lda, lda, panel, bias + first, depth, c + r * ldc + first, ldc, lanes,
                        flags);
    }
}

}  // namespace

void gemm(const float* a, int rows, int lda, const float* panels, const float* bias, int depth, int outputs, float* c,
          int ldc, int flags)
{
    multiply(a, rows, lda, panels, bias, depth, outputs, c, ldc, flags);
}

#ifdef RELIA_KERNEL_HALF
void gemm_half(const float* a, int rows, int lda, const Half* panels, const float* bias, int depth, int outputs,
               float* c, int ldc, int flags)
{
    multiply(a, rows, lda, panels, bias, depth, outputs, c, ldc, flags);
}

void to_half(const float* in, Half* out, int count)
{
    constexpr int kChunk = 8;
    for (int i = 0; i < count; i += kChunk) {
        float values[kChunk] = {};
        Half halves[kChunk];
        const int n = count - i < kChunk ? count - i : kChunk;
        for (int j = 0; j < n; ++j) values[j] = in[i + j];
        _mm_storeu_si128(reinterpret_cast<__m128i*>(halves),
                         _mm256_cvtps_ph(_mm256_loadu_ps(values), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
        for (int j = 0; j < n; ++j) out[i + j] = halves[j];
    }
}
#endif

}  // namespace relia::model::kernels::RELIA_KERNEL_NAMESPACE
