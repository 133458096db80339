#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# The per-instruction-set kernel objects define their own functions and
# nothing else: no weak or inline symbol the linker could pick, over the
# portable one, for a CPU without AVX2 or AVX-512 (model/src/kernels/gemm.hpp).
# Usage: kernel_symbols_test.sh OBJECT...  (every relia_model object; the kernels' are picked out)
set -eu
command -v nm >/dev/null || { echo "nm not installed"; exit 77; }
checked=0
for object in "$@"; do
    case "$object" in *gemm_avx2.cpp.o | *gemm_avx512.cpp.o | *gemm_portable.cpp.o) ;; *) continue ;; esac
    isa=$(basename "$object" .cpp.o | sed 's/^gemm_//')
    # Defined symbols (text, data, weak, unique), demangled.
    stray=$(nm -C --defined-only "$object" | awk '$2 !~ /^[tbdrn]$/' | grep -v "relia::model::kernels::$isa::" || true)
    if [ -n "$stray" ]; then
        echo "$object defines symbols outside relia::model::kernels::$isa:"
        echo "$stray" | head -5
        exit 1
    fi
    checked=$((checked + 1))
done
[ "$checked" -eq 3 ] || { echo "expected the 3 kernel objects, found $checked"; exit 1; }
echo "the kernel objects define only their own functions"
