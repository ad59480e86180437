#!/bin/sh
# Run a command inside a private network namespace with only loopback up and multicast routed to
# lo, so DDS discovery and CAN-over-UDP traffic of the tests can never leave this machine.
# Root: `unshare --net`; normal user: `unshare -rn` (user namespace). If neither is possible the
# command still runs, with AWOISV_PRIVATE_NETNS unset: multi-process network tests then skip.
set -eu
inner='ip link set lo up && ip route add 224.0.0.0/4 dev lo && export AWOISV_PRIVATE_NETNS=1 && exec "$@"'
for flags in "--net" "-rn"; do
    if unshare $flags true 2>/dev/null; then
        exec unshare $flags sh -c "$inner" sh "$@"
    fi
done
echo "in_private_netns: cannot create a network namespace; network tests will be skipped" >&2
exec "$@"
