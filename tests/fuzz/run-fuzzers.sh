#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Fuzzing that finds things: every fuzz target built as a libFuzzer program
# (clang, AddressSanitizer, UndefinedBehaviorSanitizer) and run for SECONDS
# from a scratch copy of its corpus, two at a time (docs/hardware.md,
# "Fuzzing"). The corpus in the tree is never changed: add what you keep by hand.
#   sh tests/fuzz/run-fuzzers.sh [SECONDS] [TARGET...]      (default 60 s, every target)
# Needs: apt-get install clang libclang-rt-14-dev. Builds in build-fuzz/.
# A finding (a crash, a leak, a sanitizer report or a failed fuzz::check) is
# kept as build-fuzz/findings/TARGET-crash-*, and the script exits 1.
set -eu
seconds=${1:-60}
[ $# -gt 0 ] && shift
source_dir=$(cd "$(dirname "$0")/../.." && pwd)
build=$source_dir/build-fuzz
command -v clang++ >/dev/null || { echo "clang++ not installed: apt-get install clang libclang-rt-14-dev"; exit 1; }
# The targets are the corpus folders, one per target (tests/fuzz/CMakeLists.txt).
targets=${*:-$(ls "$source_dir/tests/fuzz/corpus")}
mkdir -p "$build"
cmake -S "$source_dir" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
    -DCMAKE_CXX_COMPILER=clang++ -DRELIA_FUZZ=ON -DCMAKE_DISABLE_FIND_PACKAGE_Torch=ON >"$build/fuzz-build.log" 2>&1 ||
    { cat "$build/fuzz-build.log"; exit 1; }
# shellcheck disable=SC2086 # one word per target
cmake --build "$build" -j2 --target $(for t in $targets; do printf 'fuzz_%s ' "$t"; done) >>"$build/fuzz-build.log" 2>&1 ||
    { tail -40 "$build/fuzz-build.log"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$build/findings"
run_one() {  # run_one TARGET: its log in $work/TARGET.log
    mkdir -p "$work/$1"
    cp -r "$source_dir/tests/fuzz/corpus/$1/." "$work/$1/"
    "$build/tests/fuzz/fuzz_$1" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
        -artifact_prefix="$build/findings/$1-" "$work/$1" >"$work/$1.log" 2>&1 || echo "$1" >>"$work/failed"
}
# Two at a time: one per core.
set -- $targets
while [ $# -gt 0 ]; do
    run_one "$1" &
    first=$!
    if [ $# -gt 1 ]; then run_one "$2" & second=$!; else second=""; fi
    wait "$first"
    [ -n "$second" ] && wait "$second"
    shift; [ $# -gt 0 ] && shift
done
printf '%-18s %12s %8s  %s\n' target executions edges result
for t in $targets; do
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/$t.log" | tail -1)
    edges=$(sed -n 's/.* cov: \([0-9]*\) .*/\1/p' "$work/$t.log" | tail -1)
    if grep -qx "$t" "$work/failed" 2>/dev/null; then
        result="FINDING: $(ls "$build/findings" | grep "^$t-" | tr '\n' ' ')"
        cp "$work/$t.log" "$build/findings/$t.log"
    else
        result="none in ${seconds} s"
    fi
    printf '%-18s %12s %8s  %s\n' "$t" "${runs:-?}" "${edges:-?}" "$result"
done
[ ! -s "$work/failed" ] || { echo "findings in $build/findings (each target's log beside them)"; exit 1; }
echo "no findings"
