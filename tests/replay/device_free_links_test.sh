#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# The importers, the evaluation and the trainer read recordings without the
# device libraries: the tracker-source interface lives in core/, so nothing
# below daemon/ and tools/ pulls in the drivers, hidapi or libusb. Checked on
# the link lines CMake generated for binaries that link replay, data, eval
# and train (the linker's --as-needed would hide an unused library from the
# binary itself).
# Usage: device_free_links_test.sh LINK_TXT...   (CMakeFiles/<target>.dir/link.txt)
set -eu
for link in "$@"; do
    [ -f "$link" ] || { echo "no $link (a generator other than Makefiles)"; exit 77; }
    for unwanted in librelia_drivers hidapi libusb; do
        if grep -q "$unwanted" "$link"; then
            echo "$link links $unwanted"
            exit 1
        fi
    done
done
echo "none of them links a device library or the drivers"
