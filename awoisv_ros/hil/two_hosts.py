"""Two-host HIL on one machine: a controller host and a vehicle host joined by a veth pair.

Inside the runner's private network namespace (hil/isolation.py), the vehicle host is a second
network namespace, held open by a child process, with one end of a veth pair; the other end stays
with the runner, which is the controller host:

    controller host (runner's namespace)            vehicle host (child namespace)
    path_preprocessor, mpc_solver,                   plant_simulator, recorder
    wheel_angles, can_bridge, runner   hc0 10.74.0.1/24 <--veth--> hv0 10.74.0.2/24

DDS crosses the link by discovery limited to that subnet: every process gets
ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET (multicast discovery, which here can reach only the veth
subnet: each host routes 224.0.0.0/4 to its veth end and has no other interface but lo).
(The first version used unicast static peers; the monitor's missed /clock in CI that they were
dropped for came back with SUBNET, and most likely had the cause below, the interface list.)
FASTDDS_BUILTIN_TRANSPORTS=UDPv4 turns off Fast DDS's shared-memory transport (two machines share
no memory), so all traffic between the hosts goes over the veth. CAN crosses it as python-can
udp_multicast: each host routes 224.0.0.0/4 to its veth end, so can_bridge's frames reach the plant's ECU over the link
(and come back to local readers by multicast loop). Nothing is reachable beyond the two
namespaces. The namespace, the veth pair and its routes vanish with the holder process; the
controller namespace's multicast route is put back as it was. Runs go in a fresh interpreter
(hil/runner.py `_run_in_fresh_process`): Fast DDS lists a process's interfaces only once.
"""
from __future__ import annotations

import json
import subprocess
from dataclasses import dataclass

from .processes import die_with_parent, enter_netns, new_netns

CONTROLLER_IF, VEHICLE_IF = "hc0", "hv0"
CONTROLLER_ADDR, VEHICLE_ADDR = "10.74.0.1", "10.74.0.2"
PREFIX = 24
VEHICLE_NODES = ("plant_simulator", "recorder")


def _holder_setup() -> None:   # the holder: its own network namespace, dies with the runner
    die_with_parent()
    new_netns()


def host_env(env: dict) -> dict:
    """The DDS settings of both hosts' processes: discovery on the link's subnet, UDP only."""
    return {**env, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}


@dataclass
class VehicleHost:
    """The vehicle host's namespace and the veth link to it; `close()` removes both."""

    holder: subprocess.Popen
    multicast_dev: str = ""   # the controller namespace's 224.0.0.0/4 route before, put back by close()
    linked: bool = False      # the veth pair is ours (close() removes it)

    @property
    def netns(self) -> str:
        return f"/proc/{self.holder.pid}/ns/net"

    @classmethod
    def create(cls) -> VehicleHost:
        """Make the vehicle host and the link (needs CAP_NET_ADMIN here, as the runner has in its
        private namespace); OSError with the failing command otherwise."""
        try:
            holder = subprocess.Popen(["sleep", "infinity"], preexec_fn=_holder_setup, stdin=subprocess.DEVNULL)
        except (OSError, subprocess.SubprocessError) as exc:
            raise OSError(f"cannot create the vehicle host's network namespace: {exc}") from None
        host = cls(holder)
        try:
            before = json.loads(_ip("-j", "route", "show", "224.0.0.0/4") or "[]")
            host.multicast_dev = before[0].get("dev", "") if before else ""
            _ip("link", "add", CONTROLLER_IF, "type", "veth", "peer", "name", VEHICLE_IF, "netns", str(holder.pid))
            host.linked = True
            for netns, dev, addr in ((None, CONTROLLER_IF, CONTROLLER_ADDR), (host.netns, VEHICLE_IF, VEHICLE_ADDR)):
                _ip("link", "set", "lo", "up", netns=netns)
                _ip("addr", "add", f"{addr}/{PREFIX}", "dev", dev, netns=netns)
                _ip("link", "set", dev, "up", netns=netns)
                _ip("route", "replace", "224.0.0.0/4", "dev", dev, netns=netns)   # CAN over the link
        except BaseException:
            try:
                host.close()
            except OSError:   # the error that stopped the set-up is the one to report
                pass
            raise
        return host

    def link_counters(self) -> dict:
        """Packets and bytes the controller's end of the link sent and received."""
        out = _ip("-s", "-j", "link", "show", CONTROLLER_IF)
        stats = json.loads(out)[0]["stats64"]
        return {"tx_packets": stats["tx"]["packets"], "tx_bytes": stats["tx"]["bytes"],
                "rx_packets": stats["rx"]["packets"], "rx_bytes": stats["rx"]["bytes"]}

    def close(self) -> None:
        """Remove the vehicle host (its end of the link with it) and route multicast as before
        (one-host CAN after a two-host run needs its route on lo); OSError if that fails."""
        if self.holder.poll() is None:
            self.holder.terminate()
            self.holder.wait()
        if self.linked:
            try:   # the veth goes with the holder's namespace, but maybe not at once
                _ip("link", "del", CONTROLLER_IF)
            except OSError:
                pass
        if self.multicast_dev:
            _ip("route", "replace", "224.0.0.0/4", "dev", self.multicast_dev)


def _ip(*args: str, netns: str | None = None) -> str:
    """Run `ip ARGS` (in namespace `netns` if given); its output, or OSError naming the command."""
    done = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30,
                          preexec_fn=(lambda: enter_netns(netns)) if netns else None)
    if done.returncode != 0:
        raise OSError(f"ip {' '.join(args)}: {done.stderr.strip() or f'exit {done.returncode}'}")
    return done.stdout
