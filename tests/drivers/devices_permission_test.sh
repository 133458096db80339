#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# relia devices, for a device that is present but not openable: it must say
# "permission denied" and what to do. Runs relia as nobody (root bypasses
# permissions) under umockdev-run with the emulated Hydra's node made
# unreadable. Skipped (77) without root or setpriv.
# Usage: devices_permission_test.sh UMOCKDEV_RUN FIXTURES_DIR RELIA
set -eu
umockdev_run=$1 fixtures=$2 relia=$3
if [ "$(id -u)" != 0 ] || ! command -v setpriv >/dev/null; then
    echo "needs root and setpriv to run relia as nobody: skipped"
    exit 77
fi
# Somewhere nobody can read (the build tree may sit under /root).
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cp "$relia" "$fixtures/hydra.umockdev" "$fixtures/hydra-hidraw.ioctl" "$dir/"
chmod 755 "$dir"
cd "$dir"
exec setpriv --reuid=65534 --regid=65534 --clear-groups "$umockdev_run" -d hydra.umockdev \
    -i /dev/hidraw0=hydra-hidraw.ioctl -- sh -c 'chmod 000 "$UMOCKDEV_DIR/dev/hidraw0" && exec ./relia devices'
