#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# reliad links only what it runs: no importers, evaluation or trainer code
# in the binary, and none of their libraries (libzip, libtorch) loaded.
# Usage: reliad_links_test.sh RELIAD
set -eu
reliad=$1
command -v nm >/dev/null || { echo "nm not installed"; exit 77; }
found=$(nm -C "$reliad" | grep -c 'relia::\(data\|eval\|train\)::' || true)
if [ "$found" -ne 0 ]; then
    echo "reliad carries $found symbols of data/, eval/ or train/:"
    nm -C "$reliad" | grep 'relia::\(data\|eval\|train\)::' | head -5
    exit 1
fi
libraries=$(ldd "$reliad")
for unwanted in libzip libtorch libc10; do
    if echo "$libraries" | grep -q "$unwanted"; then
        echo "reliad loads $unwanted"
        exit 1
    fi
done
echo "reliad links only the daemon, drivers, replay and model code"
