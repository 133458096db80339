// SPDX-License-Identifier: Apache-2.0
// The matrix-product kernel for AVX2 + FMA: a panel row is 2 registers, 6 rows fill 12 accumulators of 16.
#define RELIA_KERNEL_NAMESPACE avx2
#define RELIA_KERNEL_LANES 8
#define RELIA_KERNEL_ROWS 6
#define RELIA_KERNEL_PAIR_ROWS 0
#define RELIA_KERNEL_HALF
#include "gemm_kernel.inc"
