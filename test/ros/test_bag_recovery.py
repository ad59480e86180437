"""Crash-safe recording (issue 11 item 9): a writer killed with SIGKILL or stopped by a full disk
leaves a bag that awoisv-report reads (at most the writer's flush period lost at the end) and
awoisv-bag-reindex turns into a finished bag; a damaged bag gives one clear line, no traceback."""
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")

from rosbags.highlevel import AnyReader  # noqa: E402

from awoisv_ros.bag.reader import read_run  # noqa: E402
from awoisv_ros.bag.recover import BagError, reindex, scan_mcap  # noqa: E402
from awoisv_ros.bag.writer import FLUSH_PERIOD, TYPESTORE, BagWriteError, BagWriter  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PERIOD_NS = 20_000_000

# A synthetic case3 run (the report's topics at 50 Hz of bag time), written by BagWriter as fast
# as it can; after `n` steps it says READY with the last stamp and waits (then it is killed).
CHILD = textwrap.dedent("""
    import sys
    import numpy as np
    from rclpy.serialization import serialize_message
    from awoisv_ros.bag.writer import TYPESTORE, BagWriter
    from awoisv_ros.frenet import load_scenario
    from awoisv_ros.nodes import conversions as cv, qos
    from awoisv_ros.nodes.diagnostics import array_msg, status_msg

    path, n = sys.argv[1], int(sys.argv[2])
    scen = load_scenario("case3")
    names = cv.wheel_joint_names(4)
    topics = (qos.GROUND_TRUTH, qos.MPC_STATUS, qos.WHEEL_CMD, qos.SPEED_CMD)
    def cdr(msg, msgtype):  # rmw's serialize_message pads beyond what rosbags' size check takes
        raw = serialize_message(msg)   # (DDS delivers it unpadded): re-serialize with rosbags
        msgdef = TYPESTORE.get_msgdef(msgtype)
        return TYPESTORE.serialize_cdr(msgdef.deserialize_cdr_le(raw[4:], 0, msgdef.cls, TYPESTORE)[0], msgtype)

    bag = BagWriter(path)
    for t in topics:
        bag.add_topic(t, qos.TOPICS[t].msgtype)
    bag.set_metadata("scenario", "case3")
    k = 0
    try:
        for k in range(n):
            t_ns = k * %(period)d
            stamp = cv.stamp_from_ns(t_ns)
            s = 50.0 + 3.0 * k * 0.02
            x, y = scen.path.cartesian(s, 0.05)
            psi = scen.path.heading(s) + scen.path.e_psi_ref_at(s)
            st = status_msg("mpc_solver: mpc solve checker", 0, "solved",
                            {"status": "solved", "iterations": 10, "solve_time_ms": 2.0, "step_time_ms": 3.0})
            msgs = {qos.GROUND_TRUTH: cv.odometry_msg(stamp, "odom", "base_link", x, y, psi, 3.0, 0.0, 0.0),
                    qos.MPC_STATUS: array_msg(stamp, [st]),
                    qos.WHEEL_CMD: cv.joint_state_msg(stamp, names, np.full(8, 0.01), np.zeros(8)),
                    qos.SPEED_CMD: cv.vector3_msg(stamp, 3.0, 1.0, 0.0)}
            for topic, msg in msgs.items():
                bag.write(topic, t_ns, cdr(msg, qos.TOPICS[topic].msgtype))
    except OSError as exc:
        print("WRITE_ERROR", type(exc).__name__, exc, flush=True)
        print("FLUSHED", bag.flushed, flush=True)
        sys.exit(3)
    print("READY", k * %(period)d, bag.flushed, flush=True)
    sys.stdin.readline()
""") % {"period": PERIOD_NS}


def _killed_bag(tmp_path, n):
    """Bag of a writer SIGKILLed after n steps; returns (bag dir, stamp of the last step written)."""
    bag = tmp_path / "bag"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(bag), str(n)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True, cwd=ROOT)
    line = child.stdout.readline().split()
    assert line and line[0] == "READY", line
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert child.returncode == -signal.SIGKILL
    return bag, int(line[1])


def test_a_killed_writer_leaves_an_unfinished_bag_rosbags_cannot_open(tmp_path):
    bag, _ = _killed_bag(tmp_path, 500)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(Exception):
        with AnyReader([bag], default_typestore=TYPESTORE):
            pass


def test_report_reads_a_killed_bag_losing_at_most_the_flush_period(tmp_path):
    from awoisv_ros.bag.report import report
    bag, last_ns = _killed_bag(tmp_path, 1000)   # 20 s of bag time
    run = read_run(bag)
    assert run.unfinished and "no metadata.yaml" in run.unfinished
    assert run.metadata.get("scenario") == "case3"    # the custom data survives the kill
    kept_ns = int(run.get("/awoisv/mpc_status").stamp_ns.max())
    lost_s = (last_ns - kept_ns) * 1e-9
    print(f"kill -9 after 20 s of bag time: {lost_s:.3f} s lost at the end (flush period {FLUSH_PERIOD} s)")
    assert 0.0 <= lost_s <= FLUSH_PERIOD <= 1.0
    metrics = report(bag, tmp_path / "report", plots=False)
    assert metrics["samples"] >= 1000 - round(FLUSH_PERIOD / 0.02) - 1
    assert metrics["scenario"] == "case3" and "no metadata.yaml" in metrics["bag_unfinished"]
    out = subprocess.run([sys.executable, "-m", "awoisv_ros.bag.report", str(bag), "--no-plots",
                          "--out", str(tmp_path / "cli")], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "warning" in out.stderr and "unfinished" not in out.stdout


def test_reindex_rebuilds_a_finished_bag_with_metadata(tmp_path):
    bag, last_ns = _killed_bag(tmp_path, 600)
    before = scan_mcap(next(bag.glob("*.mcap")))
    exe = shutil.which("awoisv-bag-reindex", path=str(Path(sys.executable).parent))
    assert exe, "awoisv-bag-reindex console script not installed"
    out = subprocess.run([exe, str(bag)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert f"{len(before.messages)} messages kept" in out.stdout
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == len(before.messages) > 0
    assert meta["custom_data"] == {"scenario": "case3"}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:   # rosbags opens it now
        stamps = [t for _, t, _ in reader.messages()]
        assert len(stamps) == len(before.messages) and stamps == sorted(stamps)
        assert {c.topic for c in reader.connections} == {c.topic for c in before.channels.values()}
    assert list(bag.glob("*.mcap.orig"))
    assert read_run(bag).unfinished == ""


def test_reindex_of_a_finished_bag_keeps_every_message(tmp_path):
    bag = tmp_path / "bag"
    with BagWriter(bag) as w:
        w.add_topic("/awoisv/speed_cmd", "geometry_msgs/msg/Vector3Stamped")
        for k in range(10):
            w.write("/awoisv/speed_cmd", k, TYPESTORE.serialize_cdr(
                TYPESTORE.types["geometry_msgs/msg/Vector3Stamped"](
                    TYPESTORE.types["std_msgs/msg/Header"](TYPESTORE.types["builtin_interfaces/msg/Time"](0, k), ""),
                    TYPESTORE.types["geometry_msgs/msg/Vector3"](1.0, 2.0, 3.0)), "geometry_msgs/msg/Vector3Stamped"))
    result = reindex(bag)
    assert result.messages == 10 and result.stop_reason == ""


def _enospc_child(tmp_path, size_kib):
    """Run CHILD with its bag on a size_kib tmpfs mounted in a private mount namespace (the mount
    is invisible outside); the bag is copied out before the namespace ends."""
    if os.geteuid() != 0 or not shutil.which("unshare"):
        pytest.skip("needs root and unshare(1) for a private mount namespace with a small tmpfs")
    mnt, out = tmp_path / "mnt", tmp_path / "copied"
    mnt.mkdir()
    script = (f"mount -t tmpfs -o size={size_kib}k awoisv_test {mnt} || exit 99; "
              f"{sys.executable} -c \"$CHILD\" {mnt}/bag 100000 </dev/null; rc=$?; cp -r {mnt}/bag {out}; exit $rc")
    res = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", script], capture_output=True,
                         text=True, cwd=ROOT, env={**os.environ, "CHILD": CHILD})
    if res.returncode == 99:
        pytest.skip(f"cannot mount a tmpfs in a private mount namespace: {res.stderr.strip()}")
    return res, out


def test_full_disk_gives_a_clear_error_and_a_readable_bag(tmp_path):
    """Disk full simulated by a 256 KiB tmpfs in a private mount namespace (unshare -m)."""
    res, bag = _enospc_child(tmp_path, 256)
    assert res.returncode == 3, res.stdout + res.stderr
    assert "Traceback" not in res.stderr
    error = next(line for line in res.stdout.splitlines() if line.startswith("WRITE_ERROR"))
    assert "BagWriteError" in error and "disk full (ENOSPC)" in error and "awoisv-bag-reindex" in error
    flushed = int(next(line for line in res.stdout.splitlines() if line.startswith("FLUSHED")).split()[1])
    scan = scan_mcap(next(bag.glob("*.mcap")))
    assert len(scan.messages) >= flushed > 0    # everything flushed before the error is intact
    run = read_run(bag)
    assert run.counts["/awoisv/mpc_status"] >= flushed // 4
    assert reindex(bag).messages == len(scan.messages)


def test_write_error_is_raised_once_then_messages_are_dropped(tmp_path):
    """Injected write error (EIO) in the MCAP file: one BagWriteError, later writes counted as dropped."""
    import errno
    w = BagWriter(tmp_path / "bag", flush_period=10.0)
    w.add_topic("/awoisv/speed_cmd", "geometry_msgs/msg/Vector3Stamped")
    storage = w._writer.storage
    real_bio = storage.bio

    class Broken:
        def __getattr__(self, name):
            return getattr(real_bio, name)

        def write(self, data):
            raise OSError(errno.EIO, "Input/output error")
    storage.bio = Broken()
    w.write("/awoisv/speed_cmd", 1, b"\x00" * 8)
    with pytest.raises(BagWriteError, match="Input/output error"):
        w.flush()
    w.write("/awoisv/speed_cmd", 2, b"\x00" * 8)
    assert w.dropped == 1
    storage.bio = real_bio
    with pytest.raises(BagWriteError):
        w.close()


@pytest.mark.parametrize("damage", ["empty_dir", "missing", "empty_mcap", "garbage_mcap", "truncated_header",
                                    "garbage_metadata", "binary_metadata", "metadata_no_info", "no_messages"])
def test_report_on_a_damaged_bag_exits_2_with_one_line(tmp_path, damage, capsys):
    from awoisv_ros.bag.report import main
    bag = tmp_path / "bag"
    if damage == "no_messages":
        with BagWriter(bag) as w:
            w.add_topic("/awoisv/speed_cmd", "geometry_msgs/msg/Vector3Stamped")
    elif damage != "missing":
        bag.mkdir()
    mcap = bag / "bag.mcap"
    if damage == "empty_mcap":
        mcap.write_bytes(b"")
    elif damage == "garbage_mcap":
        mcap.write_bytes(os.urandom(4096))
    elif damage == "truncated_header":
        mcap.write_bytes(b"\x89MCAP0\r\n\x01\x40\x00")
    elif damage in ("garbage_metadata", "binary_metadata", "metadata_no_info"):
        mcap.write_bytes(b"")
        (bag / "metadata.yaml").write_bytes({"garbage_metadata": b"rosbag2_bagfile_information: [\n  {",
                                             "binary_metadata": b"\xff\xfe\x00\x01\x80" * 20,
                                             "metadata_no_info": b"foo: 1\n"}[damage])
    if damage == "garbage_mcap":   # the installed command line, in its own process
        out = subprocess.run([sys.executable, "-m", "awoisv_ros.bag.report", str(bag), "--no-plots"],
                             capture_output=True, text=True, cwd=ROOT)
        code, err = out.returncode, out.stderr
    else:
        code, err = main([str(bag), "--no-plots"]), capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("awoisv-report: ") and "Traceback" not in err, err
    assert str(bag) in lines[0]
    if damage not in ("no_messages", "truncated_header"):   # those two are readable bags without messages
        with pytest.raises(BagError):
            read_run(bag)
        assert "awoisv-bag-reindex" in lines[0]


def test_report_summary_is_json_on_stdout(tmp_path):
    bag, _ = _killed_bag(tmp_path, 100)
    out = subprocess.run([sys.executable, "-m", "awoisv_ros.bag.report", str(bag), "--no-plots"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0 and json.loads(out.stdout)["samples"] > 0


def test_finished_bag_with_a_cut_off_summary_is_read_from_its_records(tmp_path):
    """metadata.yaml present but the MCAP's summary cut off (e.g. the disk filled up during close)."""
    bag, _ = _killed_bag(tmp_path, 100)
    reindex(bag)                                   # a finished bag ...
    complete = read_run(bag)
    assert complete.unfinished == ""
    last_ns = int(complete.get("/awoisv/mpc_status").stamp_ns.max())
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:-200])                  # ... whose footer and part of the summary are gone
    run = read_run(bag)
    assert run.unfinished.startswith("unfinished MCAP")
    assert int(run.get("/awoisv/mpc_status").stamp_ns.max()) == last_ns   # every message is still there
