// The body of gemm(), included by one file per instruction set with
// RELIA_KERNEL_NAMESPACE (the namespace to define it in), RELIA_KERNEL_LANES
// (floats per vector register), RELIA_KERNEL_ROWS (rows per block against one
// panel: as many accumulators as the registers hold) and
// RELIA_KERNEL_PAIR_ROWS (rows per block against two panels; 0: never two) defined. GCC's vector extension writes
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
inline void finish(Vec* acc, const float* bias, float* c, int lanes, int flags)  // acc: kParts registers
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

// One row (a vector) against one panel: four chains over k hide the FMA latency.
template <typename W>
inline void vector_block(const float* a, const W* panel, const float* bias, int depth, float* c, int lanes, int flags)
{
    constexpr int kChains = 4;
    Vec acc[kChains][kParts] = {};
    int k = 0;
    for (; k + kChains <= depth; k += kChains)
#pragma GCC unroll 4
        for (int u = 0; u < kChains; ++u)
#pragma GCC unroll 4
            for (int p = 0; p < kParts; ++p) acc[u][p] += load(panel + (k + u) * kPanelWidth + p * kLanes) * a[k + u];
    for (; k < depth; ++k)
#pragma GCC unroll 4
        for (int p = 0; p < kParts; ++p) acc[0][p] += load(panel + k * kPanelWidth + p * kLanes) * a[k];
    for (int p = 0; p < kParts; ++p) acc[0][p] = (acc[0][p] + acc[1][p]) + (acc[2][p] + acc[3][p]);
    finish(acc[0], bias, c, lanes, flags);
}

// ROWS rows against PANELS neighbouring panels (weights of type W): each
// input value, broadcast once, meets PANELS x 16 weights. The last panel may
// be partial (`last_lanes`).
template <int ROWS, int PANELS, typename W>
inline void block(const float* a, int lda, const W* panel, const float* bias, int depth, float* c, int ldc,
                  int last_lanes, int flags)
{
    constexpr int kVectors = PANELS * kParts;
    Vec acc[ROWS][kVectors] = {};
    for (int k = 0; k < depth; ++k) {
        Vec w[kVectors];
#pragma GCC unroll 8
        for (int q = 0; q < PANELS; ++q)
#pragma GCC unroll 4
            for (int p = 0; p < kParts; ++p) w[q * kParts + p] = load(panel + (q * depth + k) * kPanelWidth + p * kLanes);
#pragma GCC unroll 16
        for (int r = 0; r < ROWS; ++r) {
            const float x = a[r * lda + k];
#pragma GCC unroll 8
            for (int i = 0; i < kVectors; ++i) acc[r][i] += w[i] * x;
        }
    }
#pragma GCC unroll 16
    for (int r = 0; r < ROWS; ++r)
#pragma GCC unroll 8
        for (int q = 0; q < PANELS; ++q)
            finish(&acc[r][q * kParts], bias + q * kPanelWidth,
                   c + r * ldc + q * kPanelWidth, q == PANELS - 1 ? last_lanes : kPanelWidth, flags);
}

// The last rows of a column of blocks: a block of each possible size below ROWS.
template <int ROWS, int PANELS, typename W>
inline void tail(int rows, const float* a, int lda, const W* panel, const float* bias, int depth, float* c, int ldc,
                 int last_lanes, int flags)
{
    if constexpr (ROWS > 0) {
        if (rows == ROWS) return block<ROWS, PANELS>(a, lda, panel, bias, depth, c, ldc, last_lanes, flags);
        tail<ROWS - 1, PANELS>(rows, a, lda, panel, bias, depth, c, ldc, last_lanes, flags);
    }
}

// Every row against PANELS panels from output `first`.
template <int ROWS, int PANELS, typename W>
inline void panel_column(const float* a, int rows, int lda, const W* panels, const float* bias, int depth,
                         int outputs, float* c, int ldc, int first, int flags)
{
    const W* panel = panels + first * depth;
    const int last_first = first + (PANELS - 1) * kPanelWidth;
    const int last_lanes = outputs - last_first < kPanelWidth ? outputs - last_first : kPanelWidth;
    int r = 0;
    for (; r + ROWS <= rows; r += ROWS)
        block<ROWS, PANELS>(a + r * lda, lda, panel, bias + first, depth, c + r * ldc + first, ldc, last_lanes, flags);
    tail<ROWS - 1, PANELS>(rows - r, a + r * lda, lda, panel, bias + first, depth, c + r * ldc + first, ldc,
                           last_lanes, flags);
}

template <typename W>
void multiply(const float* a, int rows, int lda, const W* panels, const float* bias, int depth, int outputs, float* c,
              int ldc, int flags)
{
    int first = 0;
    if (rows == 1) {  // a vector: the weights' bandwidth is all that counts
        for (; first < outputs; first += kPanelWidth)
            vector_block(a, panels + first * depth, bias + first, depth, c + first,
                         outputs - first < kPanelWidth ? outputs - first : kPanelWidth, flags);
        return;
    }
    // Panel pairs where the registers hold them, then single panels.
    constexpr int kPairRows = RELIA_KERNEL_PAIR_ROWS;
    if constexpr (kPairRows > 0)
        for (; first + kPanelWidth < outputs; first += 2 * kPanelWidth)
            panel_column<kPairRows, 2>(a, rows, lda, panels, bias, depth, outputs, c, ldc, first, flags);
    for (; first < outputs; first += kPanelWidth)
        panel_column<RELIA_KERNEL_ROWS, 1>(a, rows, lda, panels, bias, depth, outputs, c, ldc, first, flags);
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
