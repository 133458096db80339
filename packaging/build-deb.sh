#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Builds the Debian package and checks it (docs/packaging.md):
#   packaging/build-deb.sh [BUILD_DIR]      (default build-deb)
# A Release build for /usr with Debian's hardening flags, without libtorch
# (the trainer stays out) and without the tests, CPack's DEB generator, then lintian (no errors; each
# warning left is listed in packaging/lintian-warnings with its reason) and
# the package's contents against what it must hold.
set -eu
source_dir=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build-deb}
# Debian's own compiler and linker flags, every hardening feature on (as dh would build it).
export DEB_BUILD_MAINT_OPTIONS=hardening=+all
cflags="$(dpkg-buildflags --get CPPFLAGS) $(dpkg-buildflags --get CXXFLAGS)"
ldflags=$(dpkg-buildflags --get LDFLAGS)
cmake -S "$source_dir" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr -DBUILD_TESTING=OFF \
    -DCMAKE_DISABLE_FIND_PACKAGE_Torch=ON -DCMAKE_CXX_FLAGS="$cflags" -DCMAKE_C_FLAGS="$cflags" \
    -DCMAKE_EXE_LINKER_FLAGS="$ldflags" >/dev/null
cmake --build "$build" -j2 >/dev/null
(cd "$build" && cpack -G DEB >/dev/null)
version=$(sed -n 's/^project(relia VERSION \([0-9.]*\).*/\1/p' "$source_dir/CMakeLists.txt")
deb="$build/relia_${version}_$(dpkg --print-architecture).deb"
[ -f "$deb" ] || { echo "no package at $deb"; exit 1; }

# What it must hold.
contents=$(dpkg-deb --contents "$deb" | awk '{print $6}')
for f in ./usr/bin/reliad ./usr/bin/relia ./usr/include/relia/relia_client.h \
         ./usr/lib/x86_64-linux-gnu/pkgconfig/relia-client.pc ./usr/share/relia/models/default.rlw \
         ./usr/share/relia/models/default-pelvis.rlw ./usr/share/relia/recordings/bandai-sample.rrec \
         ./usr/share/relia/reliad.example.toml ./usr/share/relia/reliad-runtime.toml \
         ./usr/lib/systemd/system/reliad.service ./usr/lib/systemd/user/reliad.service \
         ./usr/lib/sysusers.d/relia.conf ./usr/lib/udev/rules.d/70-relia.rules \
         ./usr/share/doc/relia/copyright ./usr/share/doc/relia/changelog.gz ./usr/share/doc/relia/README.md \
         ./usr/share/doc/relia/docs/daemon.md ./usr/share/man/man1/relia.1.gz ./usr/share/man/man8/reliad.8.gz \
         ./usr/lib/python3/dist-packages/relia/__init__.py ./usr/share/doc/relia/examples/python/record_npz.py; do
    printf '%s\n' "$contents" | grep -qx "$f" || { echo "the package lacks $f"; exit 1; }
done
dpkg-deb --field "$deb" Depends | grep -q 'libhidapi-hidraw0' || { echo "no library dependencies"; exit 1; }
dpkg-deb --field "$deb" Depends | grep -q 'libtorch' && { echo "the package depends on libtorch"; exit 1; }
for script in postinst prerm postrm; do
    dpkg-deb --ctrl-tarfile "$deb" | tar -t | grep -qx "./$script" || { echo "no $script"; exit 1; }
done
grep -q '^ExecStart=/usr/bin/reliad$' "$build/systemd/reliad.service" || { echo "the unit does not start /usr/bin/reliad"; exit 1; }

# lintian: no errors, and no warning but the known ones.
if command -v lintian >/dev/null; then
    report=$(lintian --no-tag-display-limit "$deb" || true)
    if printf '%s\n' "$report" | grep -q '^E:'; then printf '%s\n' "$report"; echo "lintian errors"; exit 1; fi
    unexpected=$(printf '%s\n' "$report" | grep '^W:' | awk '{print $3}' | sort -u |
        grep -vxF -f "$source_dir/packaging/lintian-warnings.list" || true)
    if [ -n "$unexpected" ]; then printf '%s\n' "$report"; echo "lintian warnings not accounted for: $unexpected"; exit 1; fi
    echo "lintian: $(printf '%s\n' "$report" | grep -c '^W:' || true) known warnings, no errors"
else
    echo "lintian not installed: not checked"
fi
echo "built and checked $deb"
