#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# relia convert as a person runs it: a folder with a bad file converts the
# rest and summarises; messages say what to do; the built-in rigs and
# --describe work on files of those rigs.
# usage: convert_test.sh RELIA WRITE_FIXTURE WORK_DIR
set -u
relia=$1 write_fixture=$2 work=$3
rm -rf "$work" && mkdir -p "$work/in/sub" "$work/out-dir"
failures=0
check() {  # check NAME COMMAND-OUTPUT-FILE PATTERN
    if grep -q -- "$3" "$2"; then echo "ok: $1"; else echo "FAILED: $1 (no \"$3\" in:)"; cat "$2"; failures=$((failures + 1)); fi
}

"$write_fixture" "$work/in/a.bvh" && "$write_fixture" "$work/in/sub/b.bvh" || exit 1
printf 'HIERARCHY\nROOT Hips\n{\n' > "$work/in/broken.bvh"

# A folder: the bad file fails, the others convert, the summary says so, exit 1.
"$relia" convert bvh "$work/in" -o "$work/out" -q > "$work/folder.txt" 2>&1
status=$?
[ $status -eq 1 ] && echo "ok: folder exit status 1" || { echo "FAILED: folder exit status $status"; failures=$((failures + 1)); }
check "folder summary" "$work/folder.txt" "summary: 2 converted, 1 failed"
check "folder names the bad file" "$work/folder.txt" "failed: .*broken.bvh:4: missing joint name\|failed: .*broken.bvh"
[ -f "$work/out/a.rrec" ] && [ -f "$work/out/sub/b.rrec" ] && echo "ok: good files written" ||
    { echo "FAILED: good files not written"; failures=$((failures + 1)); }

# -o naming a folder for one file.
"$relia" convert bvh "$work/in/a.bvh" -o "$work/out-dir" > "$work/dir.txt" 2>&1
check "-o is a folder" "$work/dir.txt" "out-dir: is a folder; -o names the output file"

# A CMU-rig file with the default (Bandai) map: the message says which map and what to do.
"$write_fixture" "$work/cmu.bvh" cmu || exit 1
"$relia" convert bvh "$work/cmu.bvh" -o "$work/cmu.rrec" > "$work/wrong-map.txt" 2>&1
check "default map hint" "$work/wrong-map.txt" "the built-in bandai map is for the Bandai Namco skeleton.*--rig NAME (bandai, cmu, daz, mixamo) or --joint-map FILE"
"$relia" convert bvh "$work/cmu.bvh" -o "$work/cmu.rrec" --rig cmu > "$work/cmu.txt" 2>&1
check "--rig cmu converts" "$work/cmu.txt" "30 frames at 30 Hz\|frames at 60 Hz.*0 of 16 checks failed"
check "--rig cmu passes its checks" "$work/cmu.txt" "0 of 16 checks failed"
"$relia" convert bvh "$work/cmu.bvh" -o "$work/x.rrec" --rig vicon > "$work/vicon.txt" 2>&1
check "unknown rig" "$work/vicon.txt" "--rig vicon: no such built-in map (bandai, cmu, daz, mixamo)"

# --describe: the hierarchy in body directions, and map lines with a map.
"$relia" convert bvh "$work/cmu.bvh" --describe --rig cmu > "$work/describe.txt" 2>&1
check "--describe hierarchy" "$work/describe.txt" "LeftForeArm .*X: "
check "--describe map lines" "$work/describe.txt" "^  left_elbow LeftForeArm [-XYZ ]*"

[ $failures -eq 0 ] && echo "convert: all checks passed" || exit 1
