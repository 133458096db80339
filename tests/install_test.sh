#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# cmake --install puts everything in place, and a C consumer builds against
# the installed client header through pkg-config alone.
#   install_test.sh BUILD_DIR WORK_DIR INSTALL_PREFIX
set -eu
build=$1
work=$2
rm -rf "$work"
DESTDIR="$work/root" cmake --install "$build" >/dev/null
prefix="$work/root$3"
for f in bin/reliad bin/relia share/relia/models/default.rlw share/relia/recordings/bandai-sample.rrec \
         share/relia/reliad.example.toml include/relia/relia_client.h lib/systemd/system/reliad.service \
         lib/sysusers.d/relia.conf lib/udev/rules.d/70-relia.rules lib/systemd/user/reliad.service \
         share/relia/reliad-runtime.toml share/man/man1/relia.1.gz share/man/man8/reliad.8.gz; do
    [ -e "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
pc=$(find "$prefix" -name relia-client.pc)
# The .pc names the real prefix; point it at the staged copy.
sed -i "s|^includedir=.*|includedir=$prefix/include|" "$pc"
[ -n "$pc" ] || { echo "not installed: relia-client.pc"; exit 1; }
grep -q "^ExecStart=$3/bin/reliad$" "$prefix/lib/systemd/system/reliad.service" ||
    { echo "the unit does not start the installed reliad"; exit 1; }
grep -q "^ExecStart=$3/bin/reliad --config $3/share/relia/reliad-runtime.toml$" "$prefix/lib/systemd/user/reliad.service" ||
    { echo "the user unit does not start the installed reliad on the runtime's configuration"; exit 1; }
cat > "$work/consumer.c" <<'C'
#include <relia/relia_client.h>
#include <stdio.h>
int main(void)
{
    relia_client client;
    int state = relia_open(&client, "relia-install-test-none");
    relia_close(&client);
    printf("state %d\n", state);
    return state == RELIA_NOT_FOUND ? 0 : 1;
}
C
cc -std=c99 -Wall -Wextra -Wpedantic -Werror $(PKG_CONFIG_PATH=$(dirname "$pc") pkg-config --cflags relia-client) \
    "$work/consumer.c" -o "$work/consumer"
"$work/consumer"
echo "installed and a C consumer built against it"
