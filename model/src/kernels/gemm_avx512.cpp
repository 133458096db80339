// SPDX-License-Identifier: Apache-2.0
// The matrix-product kernel for AVX-512: a panel row is 1 register, 11 rows (half the joint tokens) fill 11 accumulators of 32; 11 rows against a pair of panels fill 22.
#define RELIA_KERNEL_NAMESPACE avx512
#define RELIA_KERNEL_LANES 16
#define RELIA_KERNEL_ROWS 11
#define RELIA_KERNEL_PAIR_ROWS 11
#define RELIA_KERNEL_HALF
#include "gemm_kernel.inc"
