// SPDX-License-Identifier: Apache-2.0
// The matrix-product kernel for SSE2, the x86-64 baseline: a panel row is 4 registers, 2 rows fill 8 accumulators of 16.
#define RELIA_KERNEL_NAMESPACE portable
#define RELIA_KERNEL_LANES 4
#define RELIA_KERNEL_ROWS 2
#define RELIA_KERNEL_PAIR_ROWS 0
#include "gemm_kernel.inc"
