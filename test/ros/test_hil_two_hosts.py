"""Two-host HIL (issue 12 item 4): the vehicle side (plant_simulator, recorder) in its own network
namespace behind a veth pair; DDS and CAN must cross the link. Skipped unless
AWOISV_PRIVATE_NETNS=1 (the suite runs inside a private network namespace)."""
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(os.environ.get("AWOISV_PRIVATE_NETNS") != "1",
                                reason="multi-process ROS test: needs a private network namespace")

pytest.importorskip("rclpy")

from hil_process import LINE_TIMEOUT, Runner, run_dir_of  # noqa: E402

from awoisv_ros.hil import two_hosts  # noqa: E402
from awoisv_ros.hil.runner import HilOptions, run_hil  # noqa: E402


def _multicast_route() -> list:
    return json.loads(subprocess.run(["ip", "-j", "route", "show", "224.0.0.0/4"], capture_output=True,
                                     text=True, check=True).stdout or "[]")


def test_fifteen_seconds_on_two_hosts_cross_the_link(tmp_path):
    # a DDS participant in this process before the link exists (as in a campaign after one-host
    # runs): Fast DDS lists a process's interfaces once, so the run must not depend on this process
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx, domain_id=90)
    rclpy.create_node("before_the_link", context=ctx).destroy_node()
    rclpy.shutdown(context=ctx)
    env_before, route_before = dict(os.environ), _multicast_route()
    result = run_hil(HilOptions(scenario="case3", duration=15.0, out=str(tmp_path), domain_id=91,
                                report=False, two_hosts=True, timeout=LINE_TIMEOUT), log=lambda *a: None)
    assert result.ok and result.finished and result.failure == "", (result.failure, result.errors)
    assert result.hosts == 2 and result.mode == "netns" and result.sim_time_s >= 15.0
    can = json.loads((Path(result.run_dir) / "can_bridge_stats.json").read_text())
    ticks = result.plant["ticks"]
    # every state went vehicle -> controller over the veth (/odom at least), every command cycle
    # (several CAN frames and DDS samples) controller -> vehicle: no shared memory, no loopback
    assert result.link["rx_packets"] >= ticks, (result.link, ticks)
    assert result.link["tx_packets"] >= 4 * can["cycles"], (result.link, can["cycles"])
    # the ECU on the vehicle host took the command cycles (a period is missed in sim time only after
    # 0.5 s of wall time without one: a few under load, never most)
    assert result.plant["cycles"] >= ticks / 2 and result.plant["accepted"] >= 4 * result.plant["cycles"]
    # the recorder, on the vehicle host, got the controller's topics across the link
    from awoisv_ros.bag.reader import read_run
    run = read_run(result.bag)
    assert len(run.get("/awoisv/wheel_cmd").stamp_ns) >= ticks / 2
    assert len(run.get("/odom").stamp_ns) >= ticks   # the last state published is not integrated
    # this process and its namespace are left as they were: one-host CAN needs 224.0.0.0/4 on lo
    assert dict(os.environ) == env_before
    assert [r.get("dev") for r in _multicast_route()] == [r.get("dev") for r in route_before] == ["lo"]


def test_no_vehicle_host_fails_the_run_with_a_summary(tmp_path):
    # the controller's end of the link cannot be made: an interface of that name is there already
    subprocess.run(["ip", "link", "add", two_hosts.CONTROLLER_IF, "type", "veth", "peer", "name", "hx0"], check=True)
    try:
        result = run_hil(HilOptions(scenario="case3", duration=2.0, out=str(tmp_path), domain_id=92, report=False,
                                    two_hosts=True, timeout=LINE_TIMEOUT), log=lambda *a: None)
        left = subprocess.run(["ip", "link", "show", two_hosts.CONTROLLER_IF], capture_output=True).returncode
    finally:
        subprocess.run(["ip", "link", "del", two_hosts.CONTROLLER_IF], check=False)
    assert not result.ok and f"two hosts: ip link add {two_hosts.CONTROLLER_IF}" in result.failure, result.failure
    assert left == 0   # not ours: the run leaves it alone
    assert [r.get("dev") for r in _multicast_route()] == ["lo"]
    summary = json.loads((Path(result.run_dir) / "hil_summary.json").read_text())
    assert summary["status"] == "failed" and summary["failure"] == result.failure


def test_two_hosts_needs_the_private_namespace(tmp_path):
    with pytest.raises(ValueError, match="two hosts: needs the private network namespace"):
        run_hil(HilOptions(scenario="case3", duration=2.0, out=str(tmp_path), can="inprocess", two_hosts=True))


def test_sigint_to_an_installed_two_host_run_stops_it_in_order(tmp_path):
    """The installed `awoisv-hil --two-hosts`: SIGINT reaches the run in its fresh interpreter, which
    stops the nodes, closes the bag, removes the vehicle host and fails the run visibly."""
    exe = shutil.which("awoisv-hil", path=str(Path(sys.executable).parent))
    assert exe, "awoisv-hil console script not installed"
    runner = Runner(tmp_path, 93, "--two-hosts", "--duration", "60", command=[exe])
    runner.wait_line("running (first plant state received)")
    run_dir = run_dir_of(runner)
    runner.popen.send_signal(signal.SIGINT)
    code, out = runner.rest()
    assert code == 1 and "Traceback" not in out, out
    assert "FAILED: interrupted by SIGINT" in out
    summary = json.loads((run_dir / "hil_summary.json").read_text())
    assert summary["status"] == "failed" and summary["hosts"] == 2 and summary["bag_complete"], summary
    assert (run_dir / "bag" / "metadata.yaml").is_file()
    assert [r.get("dev") for r in _multicast_route()] == ["lo"]
    assert subprocess.run(["ip", "link", "show", two_hosts.CONTROLLER_IF], capture_output=True).returncode != 0
    for entry in os.listdir("/proc"):   # no orphans: nodes, the run's interpreter, the vehicle host's holder
        if entry.isdigit():
            try:
                cmdline = Path(f"/proc/{entry}/cmdline").read_bytes()
            except OSError:
                continue
            assert str(run_dir).encode() not in cmdline and b"_fresh_process_main" not in cmdline
