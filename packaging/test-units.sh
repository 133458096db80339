#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Both services under a real, booted systemd (docs/packaging.md): the
# package installed on a Debian 12 tree (test-install-purge.sh makes it),
# booted with systemd-nspawn, and checked from outside with nsenter. As root:
#   packaging/test-units.sh DEB [TREE]        (TREE default /tmp/relia-bookworm; copied, not changed)
# Checks: the system unit starts and reaches READY; `systemctl reload`
# reloads; a hung reliad (SIGSTOP) is killed by the watchdog and restarted;
# a user in the relia group reads the segment from their own session and one
# outside it is refused; VMC reaches a receiver on localhost while the
# VRChat output aimed elsewhere only fails (IPAddressDeny); the user unit
# starts in a user's manager and reaches READY with the SolarXR sockets, and
# each of its sandbox settings is in force on the running process.
# The container runs in a network namespace this script makes: loopback, and
# "elsewhere" (TEST-NET-1, 192.0.2.0/24) on a veth pair whose far end sinks
# every packet inside the namespace, so nothing the test sends leaves it.
# (A veth pair, not a dummy link: not every kernel has the dummy module.)
set -eu
deb=$(readlink -f "$1")
base=${2:-/tmp/relia-bookworm}
[ "$(id -u)" = 0 ] || { echo "skipped: needs root"; exit 0; }
command -v systemd-nspawn >/dev/null || { echo "skipped: systemd-nspawn not installed (systemd-container)"; exit 0; }
command -v ip >/dev/null || { echo "FAILED: ip not installed (iproute2); the container needs a network namespace of its own"; exit 1; }
[ -x "$base/usr/bin/apt-get" ] || { echo "skipped: no Debian tree at $base (run test-install-purge.sh first)"; exit 0; }
tree=$(mktemp -d /tmp/relia-units.XXXXXX)
log=$(mktemp)
nspawn_pid=""
netns=relia-units-$$
cleanup() {
    [ -n "$nspawn_pid" ] && kill "$nspawn_pid" 2>/dev/null && sleep 1
    ip netns delete "$netns" 2>/dev/null || true
    rm -rf "$tree" "$log"
}
trap cleanup EXIT
elsewhere=192.0.2.1
ip netns add "$netns" || { echo "FAILED: cannot make a network namespace for the container"; exit 1; }
ip -n "$netns" link set lo up
ip -n "$netns" link add elsewhere type veth peer name elsewhere-sink
ip -n "$netns" addr add 192.0.2.254/24 dev elsewhere
ip -n "$netns" link set elsewhere up
ip -n "$netns" link set elsewhere-sink up
# The sink holds no address and forwards nothing: a packet for elsewhere is
# sent on the link (no ARP to wait for) and dropped at its far end.
ip -n "$netns" neigh add "$elsewhere" \
    lladdr "$(ip -n "$netns" -br link show elsewhere-sink | awk '{print $3}')" dev elsewhere

cp -a "$base/." "$tree/"
cp "$deb" "$tree/tmp/relia.deb"
chroot "$tree" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
    apt-get install -y --no-install-recommends /tmp/relia.deb dbus libpam-systemd liblo-tools >"$log" 2>&1 ||
    { cat "$log"; echo "cannot install into the tree"; exit 1; }
chroot "$tree" useradd -m -G relia alice
chroot "$tree" useradd -m bob

systemd-nspawn -D "$tree" --register=no --keep-unit -b --console=pipe --network-namespace-path="/run/netns/$netns" >"$log" 2>&1 &
nspawn_pid=$!
# The booted systemd: nspawn's child.
inside=""
for _ in $(seq 100); do
    inside=$(pgrep -P "$nspawn_pid" -x systemd || true)
    [ -n "$inside" ] && break
    sleep 0.1
done
[ -n "$inside" ] || { cat "$log"; echo "skipped: systemd-nspawn could not boot the tree here"; exit 0; }
run() { nsenter -t "$inside" -a -- "$@"; }

# The container reaches no network but its own: its namespace is ours, not
# the host's, and holds only loopback and the sink, with no route out.
[ "$(readlink "/proc/$inside/ns/net")" != "$(readlink /proc/self/ns/net)" ] ||
    { echo "FAILED: the container shares the host's network namespace"; exit 1; }
[ "$(ip netns identify "$inside")" = "$netns" ] ||
    { echo "FAILED: the container is not in the test's namespace $netns"; exit 1; }
links=$(nsenter -t "$inside" -n ip -o link show | awk -F': ' '{sub(/@.*/, "", $2); print $2}' | sort | tr '\n' ' ')
[ "$links" = "elsewhere elsewhere-sink lo " ] ||
    { echo "FAILED: the container's namespace has links of the host's: $links"; exit 1; }
if nsenter -t "$inside" -n ip route get 1.1.1.1 >/dev/null 2>&1; then
    echo "FAILED: the container has a route off the machine"; exit 1
fi
echo "network: the container is in namespace $netns (links: $links), with no route off the machine"
state=""
for _ in $(seq 150); do
    state=$(run systemctl is-system-running 2>/dev/null || true)
    case "$state" in running|degraded) break ;; esac
    sleep 0.2
done
case "$state" in running|degraded) ;; *) echo "skipped: the booted systemd never came up ($state)"; exit 0 ;; esac
fail() { echo "FAILED: $*"; run journalctl -u reliad --no-pager -n 30 || true; exit 1; }
wait_for() {  # wait_for SECONDS COMMAND...: until it succeeds
    limit=$1; shift
    for _ in $(seq $((limit * 10))); do "$@" >/dev/null 2>&1 && return 0; sleep 0.1; done
    return 1
}
property() { run systemctl show -P "$1" reliad.service; }

# The system unit, with VMC to this machine and VRChat to elsewhere (the sink).
mkdir -p "$tree/etc/relia"
cat > "$tree/etc/relia/reliad.toml" <<TOML
[realtime]
lock_memory = false
[output]
group = "relia"
[outputs.vmc]
enabled = true
host = "127.0.0.1"
port = 39539
[outputs.vrchat]
enabled = true
host = "$elsewhere"
port = 9000
[sources.replay]
driver = "replay"
[roles.head]
source = "replay"
[roles.left_hand]
source = "replay"
[roles.right_hand]
source = "replay"
TOML
run systemd-run --unit=oscdump --property=Type=exec /usr/bin/oscdump 39539 >/dev/null
run systemctl start reliad.service || fail "the system unit did not start"
[ "$(property ActiveState)" = active ] || fail "not active"
# Type=notify: active only after READY=1; the STATUS line is reliad's.
property StatusText | grep -q "Hz to /run/relia/relia" || fail "no STATUS from reliad"
echo "system unit: started, READY, status: $(property StatusText | cut -c1-60)..."

run systemctl reload reliad.service || fail "reload"
wait_for 10 sh -c "nsenter -t $inside -a -- journalctl -u reliad --no-pager | grep -q 'reloaded the configuration'" ||
    fail "the reload was not logged"
echo "system unit: reloaded"

# A user of the relia group reads the segment in their own session; another user is refused.
run runuser -u alice -- /usr/bin/relia watch --frames 5 >"$log" 2>&1 || { cat "$log"; fail "alice cannot watch"; }
grep -q "reliad pid" "$log" || { cat "$log"; fail "alice saw no frames"; }
run runuser -u bob -- /usr/bin/relia watch --seconds 2 >"$log" 2>&1 || true
grep -q "not allowed to read it" "$log" || { cat "$log"; fail "bob was not refused"; }
echo "segment: read by a relia group member, refused to another user"

# VMC to localhost arrives; VRChat to elsewhere is refused by IPAddressDeny.
wait_for 10 sh -c "nsenter -t $inside -a -- journalctl -u oscdump --no-pager | grep -q '/VMC/Ext/Bone/Pos'" ||
    fail "no VMC bundle reached localhost"
sleep 1
run runuser -u alice -- /usr/bin/relia watch --frames 1 >"$log" 2>&1 || true
vrchat=$(grep 'output vrchat' "$log" | sed 's/  */ /g')
# systemd enforces IPAddressDeny= with BPF on the unified (cgroup v2) hierarchy only.
if [ "$(run stat -fc %T /sys/fs/cgroup)" = cgroup2fs ]; then
    printf '%s\n' "$vrchat" | grep -q " 0 sent" || { cat "$log"; fail "VRChat packets left for another machine"; }
    echo "outputs: VMC reaches localhost; elsewhere refused:$vrchat"
else
    # No BPF firewall: what reliad sent went onto the namespace's own link and no further.
    sunk=$(ip -n "$netns" -s -j link show elsewhere | sed -n 's/.*"tx":{"bytes":[0-9]*,"packets":\([0-9]*\).*/\1/p')
    [ "${sunk:-0}" -gt 0 ] || { cat "$log"; fail "VRChat's packets did not reach the namespace's sink ($vrchat)"; }
    echo "outputs: VMC reaches localhost; IPAddressDeny not checked: this systemd runs on cgroup v1, where it has no BPF firewall ($vrchat; $sunk packets into the namespace's sink, none off the machine)"
fi

# The watchdog: a stopped reliad is killed and restarted.
before=$(property MainPID)
restarts=$(property NRestarts)
run kill -STOP "$before"
wait_for 15 sh -c "[ \"\$(nsenter -t $inside -a -- systemctl show -P NRestarts reliad.service)\" -gt $restarts ]" ||
    fail "the watchdog did not restart a hung reliad"
wait_for 10 sh -c "[ \"\$(nsenter -t $inside -a -- systemctl show -P ActiveState reliad.service)\" = active ]" ||
    fail "not active again after the watchdog"
[ "$(property MainPID)" != "$before" ] || fail "the same process"
echo "watchdog: SIGSTOP'd reliad (pid $before) killed and restarted as pid $(property MainPID)"

# The user unit, in alice's user manager.
uid=$(run id -u alice)
run systemctl start "user@$uid.service" || { run journalctl -u "user@$uid.service" --no-pager -n 20 || true; fail "no user manager for alice"; }
user_ctl() { run runuser -u alice -- env XDG_RUNTIME_DIR="/run/user/$uid" systemctl --user "$@"; }
user_ctl start reliad.service || { user_ctl status reliad.service --no-pager || true; fail "the user unit did not start"; }
[ "$(user_ctl show -P ActiveState reliad.service)" = active ] || fail "the user unit is not active"
user_ctl show -P StatusText reliad.service | grep -q "relia/relia" || fail "no STATUS from the user reliad"
run test -S "/run/user/$uid/SlimeVRRpc" && run test -S "/run/user/$uid/SlimeVRInput" ||
    fail "the user service has no SolarXR sockets"
echo "user unit: started in alice's manager, READY, SlimeVRRpc and SlimeVRInput in /run/user/$uid"

# Each of the user unit's sandbox settings, seen on the running service.
pid=$(user_ctl show -P MainPID reliad.service)
proc_status=$(run cat "/proc/$pid/status")
has() { printf '%s\n' "$proc_status" | grep -q "$1"; }
has '^NoNewPrivs:[[:space:]]*1$' || fail "user unit: NoNewPrivileges not in force"
has '^CapBnd:[[:space:]]*0000000000000000$' || fail "user unit: CapabilityBoundingSet= not empty"
# One filter stack: SystemCallFilter, RestrictAddressFamilies, RestrictNamespaces, MemoryDenyWriteExecute...
has '^Seccomp:[[:space:]]*2$' || fail "user unit: no system-call filter"
[ "$(run cat "/proc/$pid/uid_map" | tr -s ' ' | sed 's/^ //')" != "0 0 4294967295" ] || fail "user unit: PrivateUsers not in force"
[ "$(run readlink "/proc/$pid/ns/uts")" != "$(run readlink /proc/1/ns/uts)" ] || fail "user unit: ProtectHostname not in force"
# Its mount namespace (as the container's root, who may write anything not read-only).
in_service() { run nsenter -t "$pid" -m -- "$@" 2>/dev/null; }
mounts=$(in_service cat /proc/self/mountinfo)
mount_options() { printf '%s\n' "$mounts" | awk -v p="$1" '$5 == p {print $6 " " $NF}' | tail -1; }
in_service touch /usr/relia-probe && fail "user unit: ProtectSystem=strict, but /usr is writable"
in_service touch /etc/relia-probe && fail "user unit: ProtectSystem=strict, but /etc is writable"
in_service touch /home/alice/relia-probe && fail "user unit: ProtectHome=read-only, but the home is writable"
state=$(run sh -c "tr '\\0' '\\n' < /proc/$pid/environ" | sed -n 's/^STATE_DIRECTORY=//p')
[ -n "$state" ] || fail "user unit: no StateDirectory"
in_service touch "$state/probe" || fail "user unit: its state folder $state is not writable"
in_service touch "/run/user/$uid/relia-probe" || fail "user unit: \$XDG_RUNTIME_DIR is not writable"
run rm -f "$state/probe" "/run/user/$uid/relia-probe"
run touch /tmp/relia-outside
in_service test -e /tmp/relia-outside && fail "user unit: PrivateTmp not in force"
# PrivateDevices: a /dev of its own, without the container's /dev/net/tun.
run test -e /dev/net/tun || fail "the container has no /dev/net/tun to check PrivateDevices with"
in_service test -e /dev/net/tun && fail "user unit: PrivateDevices not in force"
mount_options /proc/sys | grep -q '^ro' || fail "user unit: ProtectKernelTunables: /proc/sys is $(mount_options /proc/sys)"
mount_options /sys/fs/cgroup | grep -q '^ro' || fail "user unit: ProtectControlGroups: /sys/fs/cgroup is $(mount_options /sys/fs/cgroup)"
echo "user unit: sandbox in force (no new privileges, no capabilities, system-call filter, own user and UTS namespaces; /usr, /etc and home read-only, the state folder and runtime folder writable; private /tmp and /dev; kernel tunables and cgroups read-only)"
echo "both units checked under a booted systemd"
