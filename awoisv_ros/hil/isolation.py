"""Keeping HIL traffic on this machine: private network namespace or one-process CAN.

DDS: every process gets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. rmw_fastrtps then clears the
multicast discovery locators and announces only to 127.0.0.1 (initial peers), and user data goes
over shared memory or UDP unicast to this host's own addresses, which the kernel routes over lo.
CAN: python-can 'udp_multicast' would send to a multicast group on the default route, so it is
used only inside a private network namespace (only lo, multicast routed to lo). Modes:
- netns: the runner re-executes itself under `unshare --net` (root) or `unshare -rn` (user
  namespace, no root) with lo up and 224.0.0.0/4 routed to lo; every node is its own process and
  CAN is udp_multicast between can_bridge and plant_simulator. Nothing can leave the namespace.
- inprocess: no namespace can be made: can_bridge and plant_simulator run composed in one process
  on python-can's 'virtual' bus (in-process queues, no socket); DDS stays on localhost as above.
- socketcan: a real or vcan device (given by the user, e.g. vcan0); host namespace, DDS as above.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

NETNS_ENV = "AWOISV_PRIVATE_NETNS"
_INNER = ('ip link set lo up && ip route add 224.0.0.0/4 dev lo && '
          f'export {NETNS_ENV}=1 && exec "$@"')


def in_private_netns() -> bool:
    return os.environ.get(NETNS_ENV) == "1"


def unshare_flags() -> list[str] | None:
    """Flags of `unshare` that create a network namespace here (root first), or None."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return None
    for flags in (["--net"], ["-rn"]):
        try:
            ok = subprocess.run(["unshare", *flags, "true"], capture_output=True, timeout=10).returncode == 0
        except (OSError, subprocess.TimeoutExpired):
            ok = False
        if ok:
            return flags
    return None


def reexec_in_netns(argv: list[str]) -> None:
    """Replace this process by `argv` run inside a new private network namespace (no return);
    raises OSError when no namespace can be created."""
    flags = unshare_flags()
    if flags is None:
        raise OSError("cannot create a network namespace (unshare/ip missing or not permitted)")
    sys.stdout.flush()
    sys.stderr.flush()
    os.execvp("unshare", ["unshare", *flags, "sh", "-c", _INNER, "sh", *argv])


def ros_env(domain_id: int, base: dict | None = None) -> dict:
    """Environment for the nodes: localhost-only discovery on the given domain."""
    env = dict(os.environ if base is None else base)
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated; it would override the discovery range
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain_id),
               PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0")
    # One BLAS/OpenMP thread per node: the nodes are many small processes on few cores, where idle
    # BLAS worker threads spinning for work cost more than the parallelism gains.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    return env
