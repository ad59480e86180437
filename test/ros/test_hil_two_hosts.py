"""Two-host HIL (issue 12 item 4): the vehicle side (plant_simulator, recorder) in its own network
namespace behind a veth pair; DDS and CAN must cross the link. Skipped unless
AWOISV_PRIVATE_NETNS=1 (the suite runs inside a private network namespace)."""
import json
import os
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(os.environ.get("AWOISV_PRIVATE_NETNS") != "1",
                                reason="multi-process ROS test: needs a private network namespace")

pytest.importorskip("rclpy")

from awoisv_ros.hil import two_hosts  # noqa: E402
from awoisv_ros.hil.runner import HilOptions, run_hil  # noqa: E402

LINE_TIMEOUT = 600.0   # s, only a bound for a broken run (the machine may be loaded)


def test_fifteen_seconds_on_two_hosts_cross_the_link(tmp_path):
    before = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",   # as any run leaves it
              "FASTDDS_BUILTIN_TRANSPORTS": os.environ.get("FASTDDS_BUILTIN_TRANSPORTS")}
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
    # the runner restores what it set for its own monitor
    assert {k: os.environ.get(k) for k in before} == before


def test_no_vehicle_host_fails_the_run_with_a_summary(tmp_path, monkeypatch):
    def refuse():
        raise OSError("cannot create the vehicle host's network namespace: not permitted")

    monkeypatch.setattr(two_hosts.VehicleHost, "create", staticmethod(refuse))
    result = run_hil(HilOptions(scenario="case3", duration=2.0, out=str(tmp_path), domain_id=92, report=False,
                                two_hosts=True, timeout=LINE_TIMEOUT), log=lambda *a: None)
    assert not result.ok and "two hosts: cannot create" in result.failure
    summary = json.loads((Path(result.run_dir) / "hil_summary.json").read_text())
    assert summary["status"] == "failed" and summary["failure"] == result.failure


def test_two_hosts_needs_the_private_namespace(tmp_path):
    with pytest.raises(ValueError, match="two hosts: needs the private network namespace"):
        run_hil(HilOptions(scenario="case3", duration=2.0, out=str(tmp_path), can="inprocess", two_hosts=True))
