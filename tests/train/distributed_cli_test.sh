#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Data-parallel `relia train` as people run it, two ranks on 127.0.0.1: a
# rank killed mid-run stops the other with a clear error within the timeout,
# and the restarted ranks resume from the checkpoint and end exactly where an
# uninterrupted run ends.
# usage: distributed_cli_test.sh RELIA DATA_DIR WORK_DIR
set -u
relia=$1 data=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
base="--config tiny --data $data --iterations 120 --batch 8 --length 16 --seed 9"
common="$base --rank-timeout 10"
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# Uninterrupted, with the local launcher.
"$relia" train $common -o "$work/whole" --processes 2 > "$work/whole.log" 2>&1 || { cat "$work/whole.log"; exit 1; }

# Interrupted: rank 1 killed once the first checkpoint (iteration 50) is written.
p=$(port)
"$relia" train $common -o "$work/cut" --world-size 2 --rank 0 --master 127.0.0.1:$p > "$work/rank0.log" 2>&1 &
rank0=$!
"$relia" train $common -o "$work/cut" --world-size 2 --rank 1 --master 127.0.0.1:$p > "$work/rank1.log" 2>&1 &
rank1=$!
for i in $(seq 1 300); do
    [ -f "$work/cut/iteration.txt" ] && break
    sleep 0.1
done
kill -9 $rank1
start=$(date +%s)
wait $rank0
status=$?
elapsed=$(( $(date +%s) - start ))
[ $status -ne 0 ] || { echo "FAILED: rank 0 went on without rank 1"; cat "$work/rank0.log"; exit 1; }
grep -q "rank 0 of 2: .* failed (.*): another rank stopped or cannot be reached" "$work/rank0.log" ||
    { echo "FAILED: no clear error"; cat "$work/rank0.log"; exit 1; }
[ $elapsed -le 15 ] || { echo "FAILED: rank 0 took $elapsed s to notice"; exit 1; }
echo "ok: rank 0 stopped $elapsed s after rank 1 was killed: $(grep -o 'rank 0 of 2: .*' "$work/rank0.log" | head -1)"

# Restarted: both resume from the checkpoint and end where the whole run ended.
p=$(port)
"$relia" train $common -o "$work/cut" --world-size 2 --rank 1 --master 127.0.0.1:$p > "$work/rank1b.log" 2>&1 &
"$relia" train $common -o "$work/cut" --world-size 2 --rank 0 --master 127.0.0.1:$p > "$work/rank0b.log" 2>&1 ||
    { cat "$work/rank0b.log"; exit 1; }
wait
grep -q "resuming .* at iteration" "$work/rank0b.log" || { echo "FAILED: did not resume"; cat "$work/rank0b.log"; exit 1; }
"$relia" export "$work/whole" -o "$work/whole.rlw" > /dev/null && "$relia" export "$work/cut" -o "$work/cut.rlw" > /dev/null
cmp "$work/whole.rlw" "$work/cut.rlw" || { echo "FAILED: the resumed run's weights differ"; exit 1; }
echo "ok: $(grep -o 'resuming .* at iteration [0-9]*' "$work/rank0b.log"), weights identical to the uninterrupted run"

# A rank that never comes: a clear error in bounded time.
"$relia" train $base -o "$work/alone" --world-size 2 --rank 0 --master 127.0.0.1:$(port) --rank-timeout 3 > "$work/alone.log" 2>&1 &&
    { echo "FAILED: trained alone"; exit 1; }
grep -q "cannot join the training group" "$work/alone.log" || { cat "$work/alone.log"; exit 1; }
echo "distributed training: all checks passed"
