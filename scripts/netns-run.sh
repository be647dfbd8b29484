#!/bin/sh
# Runs its arguments inside a private network namespace with no route out: only loopback and a
# veth pair (10.77.0.1/24 <-> 10.77.0.2/24) that carries multicast, so DDS discovery works
# between the processes and threads inside and never reaches the machine's own network.
#
#   scripts/netns-run.sh cargo test -p rung-ros --test dds -- --ignored --test-threads=1
#
# Needs root (or unprivileged user namespaces) for `unshare --net`.
set -eu
if [ "$#" -eq 0 ]; then
    echo "usage: scripts/netns-run.sh COMMAND [ARGS...]" >&2
    exit 2
fi
exec unshare --net sh -c '
    set -e
    ip link set lo up
    ip link add veth0 type veth peer name veth1
    ip link set veth0 multicast on up
    ip link set veth1 multicast on up
    ip addr add 10.77.0.1/24 dev veth0
    ip addr add 10.77.0.2/24 dev veth1
    ip route add 224.0.0.0/4 dev veth0
    exec "$@"' sh "$@"
