"""HIL runner plumbing: traffic isolation modes, node environment, overrides, shared-memory clean-up,
and a measurement that localhost-only DDS discovery sends nothing to a non-loopback interface."""
import os
import resource
import shutil
import subprocess
import sys
import textwrap
import uuid

import pytest
import yaml

from awoisv_ros.hil import isolation
from awoisv_ros.hil.processes import SHM_DIR, ProcessGroup, ShmTracker, scheduling
from awoisv_ros.hil.runner import HilOptions, _groups, overrides, plant_rt_priority, resolve_mode, run_hil


def test_modes_and_process_groups(monkeypatch):
    monkeypatch.setenv(isolation.NETNS_ENV, "1")
    assert resolve_mode("auto") == "netns"
    monkeypatch.delenv(isolation.NETNS_ENV)
    assert resolve_mode("auto") == "inprocess"
    with pytest.raises(ValueError, match="not inside a private network namespace"):
        resolve_mode("netns")
    with pytest.raises(ValueError):
        resolve_mode("tcp")
    assert [n for n, _ in _groups("netns", False)] == ["recorder", "path_preprocessor", "mpc_solver",
                                                        "wheel_angles", "can_bridge", "plant_simulator"]
    # without a namespace the CAN users share one process on the in-process virtual bus
    assert ("can_plant", ["can_bridge", "plant_simulator"]) in _groups("inprocess", False)


def test_node_environment_is_localhost_only_and_single_threaded_blas():
    env = isolation.ros_env(42, {"ROS_LOCALHOST_ONLY": "1", "PATH": "/bin"})
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and env["ROS_DOMAIN_ID"] == "42"
    assert "ROS_LOCALHOST_ONLY" not in env and env["OPENBLAS_NUM_THREADS"] == "1"


def test_overrides_route_can_and_time_per_mode(tmp_path):
    opts = HilOptions(scenario="case1", controller="ltvmpc", duration=5.0)
    netns = overrides(opts, "netns", tmp_path)
    assert netns["can_bridge"]["ros__parameters"]["can_interface"] == "udp_multicast"
    assert netns["plant_simulator"]["ros__parameters"]["use_sim_time"] is False
    # sim time: no receive-time stats files (they are real-time benchmark logs)
    assert netns["mpc_solver"]["ros__parameters"] == {"use_sim_time": True, "controller": "ltvmpc", "stats_file": ""}
    rt = overrides(HilOptions(scenario="case1", realtime=True), "netns", tmp_path)
    for node in ("path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge"):
        assert rt[node]["ros__parameters"]["stats_file"] == str(tmp_path / f"{node}_stats.json")
    inproc = overrides(opts, "inprocess", tmp_path)
    assert inproc["can_bridge"]["ros__parameters"]["can_interface"] == "virtual"
    assert inproc["can_bridge"]["ros__parameters"]["can_channel"] == \
        inproc["plant_simulator"]["ros__parameters"]["can_channel"]
    assert "scenario=case1" in inproc["recorder"]["ros__parameters"]["metadata"]
    yaml.safe_dump(netns)  # valid ROS params file content


def test_shm_tracker_removes_only_unused_files_of_our_processes():
    name = f"fastrtps_awoisv_test_{uuid.uuid4().hex[:12]}"
    other = f"fastrtps_awoisv_test_{uuid.uuid4().hex[:12]}"
    for n in (name, other):
        (SHM_DIR / n).write_bytes(b"\0" * 4096)
    (SHM_DIR / (name + "_el")).write_bytes(b"")
    holder = ("import mmap, sys, time\nf = open(sys.argv[1], 'r+b')\nm = mmap.mmap(f.fileno(), 4096)\n"
              "print('mapped', flush=True)\ntime.sleep(60)\n")
    ours = subprocess.Popen([sys.executable, "-c", holder, str(SHM_DIR / name)], stdout=subprocess.PIPE)
    theirs = subprocess.Popen([sys.executable, "-c", holder, str(SHM_DIR / other)], stdout=subprocess.PIPE)
    try:
        assert ours.stdout.readline() == b"mapped\n" and theirs.stdout.readline() == b"mapped\n"
        tracker = ShmTracker()
        tracker.observe([ours.pid])
        assert name in tracker.seen and other not in tracker.seen
        assert tracker.cleanup() == []                  # still mapped by a live process: kept
        ours.kill()
        ours.wait()
        removed = tracker.cleanup()
        assert removed == sorted([name, name + "_el"])  # the segment and its lock file
        assert (SHM_DIR / other).exists()               # not ours: untouched
    finally:
        for p in (ours, theirs):
            p.kill()
            p.wait()
        for n in (name, name + "_el", other):
            (SHM_DIR / n).unlink(missing_ok=True)


def test_a_mapping_of_an_unlinked_file_is_not_reported_as_a_file_in_use():
    import mmap

    from awoisv_ros.hil.processes import _mapped_shm
    name = f"fastrtps_awoisv_test_{uuid.uuid4().hex[:12]}"
    (SHM_DIR / name).write_bytes(b"\0" * 4096)
    with open(SHM_DIR / name, "r+b") as fh, mmap.mmap(fh.fileno(), 4096):
        assert name in _mapped_shm(os.getpid())
        (SHM_DIR / name).unlink()
        assert name not in _mapped_shm(os.getpid())   # mapped and held open, but gone from /dev/shm


_PAIR = textwrap.dedent("""
    import sys, time, rclpy
    from std_msgs.msg import Header
    rclpy.init()
    if sys.argv[1] == "talker":
        node = rclpy.create_node("talker"); pub = node.create_publisher(Header, "chatter", 10)
        t0 = time.monotonic()   # ready signal: the listener matched (bound: 40 s on a loaded machine)
        while pub.get_subscription_count() == 0 and time.monotonic() - t0 < 40:
            rclpy.spin_once(node, timeout_sec=0.05)
        for i in range(60):
            pub.publish(Header(frame_id=str(i))); rclpy.spin_once(node, timeout_sec=0.05)
    else:
        node = rclpy.create_node("listener"); got = []
        node.create_subscription(Header, "chatter", got.append, 10)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 45 and len(got) < 20:
            rclpy.spin_once(node, timeout_sec=0.05)
        print(len(got))
""")
_NETNS = ('ip link set lo up && echo 1 > /proc/sys/net/ipv6/conf/all/disable_ipv6 && '
          'echo 1 > /proc/sys/net/ipv6/conf/default/disable_ipv6 && '
          'ip link add awoisv0 type veth peer name awoisv1 && ip addr add 10.213.0.1/24 dev awoisv0 && '
          'ip link set awoisv1 up && ip link set awoisv0 up && ip route add default dev awoisv0 && '
          '(python3_bin -c "$PAIR" talker & python3_bin -c "$PAIR" listener > "$OUT"; wait) && '
          'grep awoisv0: /proc/net/dev')


def _dds_pair_tx_packets(tmp_path, discovery_range: str):
    """Talker + listener in a fresh namespace whose default route is one end of a veth pair that
    ends in the same namespace (IPv6 off, so the kernel itself sends nothing there); returns
    (messages received, packets transmitted on that interface)."""
    flags = isolation.unshare_flags()
    if flags is None or shutil.which("ip") is None:
        pytest.skip("cannot create a network namespace here")
    out = tmp_path / f"listener_{discovery_range}.txt"
    env = dict(os.environ, PAIR=_PAIR, OUT=str(out), ROS_AUTOMATIC_DISCOVERY_RANGE=discovery_range,
               ROS_DOMAIN_ID="91")
    env.pop("ROS_LOCALHOST_ONLY", None)
    cmd = _NETNS.replace("python3_bin", sys.executable)
    proc = subprocess.run(["unshare", *flags, "sh", "-c", cmd], env=env, capture_output=True, timeout=90)
    if b"Unknown device type" in proc.stderr:
        pytest.skip("no veth support in this kernel")
    assert proc.returncode == 0, proc.stderr.decode()
    tx_packets = int(proc.stdout.decode().split(":", 1)[1].split()[9])   # /proc/net/dev transmit packets
    return int(out.read_text().strip() or 0), tx_packets


def test_localhost_discovery_sends_nothing_off_loopback(tmp_path):
    received, tx = _dds_pair_tx_packets(tmp_path, "LOCALHOST")
    assert received >= 20          # the two processes did talk
    assert tx == 0                 # and not one packet went to the non-loopback interface
    # control: the default (SUBNET) range multicasts its announcements out of that interface,
    # so the measurement would see a leak
    _, tx_subnet = _dds_pair_tx_packets(tmp_path, "SUBNET")
    assert tx_subnet > 0


def test_process_group_starts_real_time_children_where_permitted(tmp_path):
    group = ProcessGroup(dict(os.environ), tmp_path)
    probe = [sys.executable, "-c", "import os; print(os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)"]
    for name, rt in (("plain", 0), ("fifo", 7)):
        group.start(name, probe, rt_priority=rt).popen.wait(timeout=30)
    assert (tmp_path / "plain.log").read_text().split() == [str(os.SCHED_OTHER), "0"]
    fifo = (tmp_path / "fifo.log").read_text().split()
    permitted = os.geteuid() == 0 or resource.getrlimit(resource.RLIMIT_RTPRIO)[0] >= 7
    assert fifo == ([str(os.SCHED_FIFO), "7"] if permitted else [str(os.SCHED_OTHER), "0"])
    assert scheduling(os.getpid()) == "normal"


@pytest.mark.parametrize("plant", [10, 12, -1])
def test_plant_priority_must_stay_below_the_tracker(tmp_path, plant):
    with pytest.raises(ValueError, match="plant_rt_priority"):
        run_hil(HilOptions(realtime=True, out=str(tmp_path), rt_priority=10, plant_rt_priority=plant),
                log=lambda *a: None)
    assert not any(tmp_path.iterdir())      # rejected before anything started


def test_plant_priority_defaults_below_the_tracker_and_is_off_without_it():
    assert plant_rt_priority(10, None) == 5
    assert plant_rt_priority(3, None) == 2           # a lower tracker priority: one below it
    assert plant_rt_priority(1, None) == 0
    assert plant_rt_priority(0, None) == plant_rt_priority(0, 5) == 0   # tracker normal: plant normal
    assert plant_rt_priority(10, 0) == 0 and plant_rt_priority(10, 9) == 9
