#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Installs the package on a clean Debian 12 tree and purges it, and says
# what it left behind (docs/packaging.md). As root, with the Debian mirror:
#   packaging/test-install-purge.sh DEB [TREE]     (TREE default /tmp/relia-bookworm)
# debootstrap makes the tree once (kept for later runs); apt installs the
# package with its dependencies inside it (chroot: no systemd or udev runs,
# so the maintainer scripts take their no-init paths, and systemd-sysusers
# makes the user). Then: the files are there and the user exists; reliad
# --check reads the example configuration; purge; every path the install
# added is gone except the relia user's entries (Debian keeps system users)
# and apt's and dpkg's own records.
set -eu
deb=$(readlink -f "$1")
tree=${2:-/tmp/relia-bookworm}
# The mirror this machine's apt uses (CI reaches no other), unless given.
host_mirror=$(sed -n 's/^URIs: *\([^ ]*\).*/\1/p' /etc/apt/sources.list.d/debian.sources 2>/dev/null | head -1)
[ -n "$host_mirror" ] || host_mirror=$(sed -n 's/^deb  *\(http[^ ]*\)  *bookworm .*/\1/p' /etc/apt/sources.list 2>/dev/null | head -1)
mirror=${RELIA_DEBIAN_MIRROR:-${host_mirror:-http://deb.debian.org/debian}}
[ "$(id -u)" = 0 ] || { echo "skipped: needs root (debootstrap, chroot)"; exit 0; }
command -v debootstrap >/dev/null || { echo "skipped: debootstrap not installed"; exit 0; }
if [ ! -x "$tree/usr/bin/apt-get" ]; then
    debootstrap --variant=minbase bookworm "$tree" "$mirror" >/dev/null ||
        { echo "skipped: debootstrap failed (no mirror at $mirror?)"; rm -rf "$tree"; exit 0; }
fi
log=$(mktemp)
# A command in the tree; its output only when it fails.
in_tree() {
    chroot "$tree" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive "$@" >"$log" 2>&1 ||
        { cat "$log"; echo "failed in the tree: $*"; exit 1; }
}
mount -t proc proc "$tree/proc" 2>/dev/null || true
trap 'umount "$tree/proc" 2>/dev/null || true; rm -f "$log"' EXIT
in_tree apt-get update
# The dependencies first, so that what the package itself adds can be told apart.
cp "$deb" "$tree/tmp/relia.deb"
deps=$(dpkg-deb --field "$deb" Depends | tr ',' '\n' | sed 's/(.*)//; s/|.*//; s/ //g' | grep -v '^$')
in_tree apt-get install -y --no-install-recommends $deps
snapshot() {
    (cd "$tree" && find . -xdev \( -path ./proc -o -path ./tmp -o -path ./var/cache -o -path ./var/log \
        -o -path ./var/lib/apt -o -path ./var/lib/dpkg \) -prune -o -print | sort)
}
snapshot > "$tree/../relia-before.txt"

in_tree apt-get install -y --no-install-recommends /tmp/relia.deb
snapshot > "$tree/../relia-installed.txt"
# The snapshots see what the package adds (else "nothing left" would say nothing).
comm -13 "$tree/../relia-before.txt" "$tree/../relia-installed.txt" | grep -qx './usr/bin/reliad' ||
    { echo "the snapshot does not see the installed files"; exit 1; }
for f in /usr/bin/reliad /usr/bin/relia /usr/share/relia/models/default.rlw /usr/lib/systemd/system/reliad.service \
         /usr/lib/systemd/user/reliad.service /usr/lib/sysusers.d/relia.conf /usr/lib/udev/rules.d/70-relia.rules; do
    [ -e "$tree$f" ] || { echo "not installed: $f"; exit 1; }
done
# postinst records the unit's state, so that purge can remove links an admin made.
if [ -x "$tree/usr/bin/deb-systemd-helper" ]; then
    [ -e "$tree/var/lib/systemd/deb-systemd-helper-enabled/reliad.service.dsh-also" ] ||
        { echo "postinst did not record reliad.service's state (deb-systemd-helper update-state)"; exit 1; }
fi
in_tree getent passwd relia
in_tree getent group relia
in_tree /usr/bin/reliad --check --config /usr/share/relia/reliad.example.toml
in_tree /usr/bin/relia --help
# Debian's python3 imports the reader (and the byte-code it compiles goes with the package).
in_tree python3 -c 'import relia; assert relia.JOINT_NAMES[relia.HEAD] == "head"'
mkdir -p "$tree/var/lib/relia" && echo "height = 1.8" > "$tree/var/lib/relia/calibration.toml"  # as a calibration leaves it

in_tree apt-get purge -y relia
snapshot > "$tree/../relia-after.txt"
left=$(comm -13 "$tree/../relia-before.txt" "$tree/../relia-after.txt")
if [ -n "$left" ]; then echo "left behind after purge:"; printf '%s\n' "$left"; exit 1; fi
changed=""
for f in etc/passwd etc/group etc/shadow etc/gshadow; do
    grep -q '^relia:' "$tree/$f" && changed="$changed /$f"
done
echo "installed and purged on Debian 12: nothing left behind but the relia user in$changed (Debian policy keeps system users)"
