"""rosbag2 (MCAP) writing, reading and the report: writer round trip, recorder node, clean close on
SIGINT/SIGTERM, metrics of a synthetic run equal compute_metrics on the same samples."""
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.bag.reader import read_run  # noqa: E402
from awoisv_ros.bag.report import report  # noqa: E402
from awoisv_ros.bag.writer import BagWriter  # noqa: E402
from awoisv_ros.frenet import load_scenario  # noqa: E402
from awoisv_ros.metrics import compute_metrics  # noqa: E402
from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import qos  # noqa: E402
from awoisv_ros.nodes.diagnostics import array_msg, status_msg  # noqa: E402
from awoisv_ros.nodes.recorder import RecorderNode  # noqa: E402

DOMAIN_ID = 76
NAMES = cv.wheel_joint_names(4)


def _record(ros, path, topics, metadata):
    """A RecorderNode writing `topics` to `path` plus publishers for them (all matched)."""
    rec = ros.add(RecorderNode(context=ros.context, parameter_overrides=[
        Parameter("bag_path", value=str(path)), Parameter("topics", value=list(topics)),
        Parameter("metadata", value=list(metadata))]))
    test = ros.node("bag_publisher")
    pubs = {t: qos.publisher(test, t) for t in topics}
    for p in pubs.values():
        ros.wait_matched(p)
    return rec, pubs


def _synthetic_run(ros, path, n=200, truth_gaps=()):
    """Publish a run along case3 with a known lateral offset and heading error and solver figures
    per step, recorded by the recorder node (raw CDR as received); no ground truth at the steps
    in truth_gaps (a lost best-effort sample)."""
    scen = load_scenario("case3")
    rng = np.random.default_rng(1)
    t = np.arange(n) * 0.02
    s = 50.0 + 3.0 * t
    d = 0.1 * np.sin(2 * np.pi * t)
    e_err = np.radians(2.0) * np.cos(2 * np.pi * t)
    wheels = 0.05 * np.sin(np.outer(t, np.arange(1, 9)))
    solve = rng.uniform(1e-3, 4e-3, n)
    iters = rng.integers(5, 40, n)
    status = ["solved"] * (n - 2) + ["solved_inaccurate", "shifted_previous"]
    topics = (qos.GROUND_TRUTH, qos.MPC_STATUS, qos.WHEEL_CMD, qos.SPEED_CMD)
    rec, pubs = _record(ros, path, topics, ["scenario=case3"])
    for k in range(n):
        stamp = cv.stamp_from_ns(k * 20_000_000)
        x, y = scen.path.cartesian(s[k], d[k])
        psi = scen.path.heading(s[k]) + scen.path.e_psi_ref_at(s[k]) + e_err[k]
        if k not in truth_gaps:
            pubs[qos.GROUND_TRUTH].publish(cv.odometry_msg(stamp, "odom", "base_link", x, y, psi, 3.0, 0.0, 0.0))
        st = status_msg("mpc_solver: mpc solve checker", 0, status[k],
                        {"status": status[k], "iterations": int(iters[k]), "solve_time_ms": solve[k] * 1e3,
                         "step_time_ms": solve[k] * 2e3})
        pubs[qos.MPC_STATUS].publish(array_msg(stamp, [st]))
        pubs[qos.WHEEL_CMD].publish(cv.joint_state_msg(stamp, NAMES, wheels[k], np.zeros(8)))
        pubs[qos.SPEED_CMD].publish(cv.vector3_msg(stamp, 3.0, 1.0, 0.0))
        ros.spin_for(0.004)
    expected = {t: n - (len(truth_gaps) if t == qos.GROUND_TRUTH else 0) for t in topics}
    assert ros.spin_until(lambda: all(rec.bag.counts[t] == expected[t] for t in topics), 10.0), rec.bag.counts
    rec.close()
    return d, e_err, wheels, solve, iters, status


def test_writer_round_trip_keeps_values_metadata_and_qos(ros, tmp_path):
    _synthetic_run(ros, tmp_path / "bag", n=30)
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["custom_data"] == {"scenario": "case3"}
    assert meta["files"][0]["path"].endswith(".mcap")
    qos_of = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]
              for t in meta["topics_with_message_count"]}
    assert qos_of["/awoisv/wheel_cmd"]["reliability"] == "best_effort"
    run = read_run(tmp_path / "bag")
    assert run.counts == {qos.GROUND_TRUTH: 30, qos.MPC_STATUS: 30, qos.WHEEL_CMD: 30, qos.SPEED_CMD: 30}
    wheels = run.get(qos.WHEEL_CMD)
    np.testing.assert_array_equal(wheels.stamp_ns, np.arange(30) * 20_000_000)
    assert wheels["position"].shape == (30, 8)
    assert list(run.get(qos.MPC_STATUS)["status"][-2:]) == ["solved_inaccurate", "shifted_previous"]


def test_writer_refuses_existing_path_and_unknown_types(tmp_path):
    (tmp_path / "exists").mkdir()
    with pytest.raises(ValueError, match="exists"):
        BagWriter(tmp_path / "exists")
    with BagWriter(tmp_path / "b") as bag:
        with pytest.raises(ValueError, match="typestore"):
            bag.add_topic("/x", "awoisv_msgs/msg/Nope")


def test_report_of_a_synthetic_run_matches_compute_metrics(ros, tmp_path):
    d, e_err, wheels, solve, iters, status = _synthetic_run(ros, tmp_path / "bag")
    metrics = report(tmp_path / "bag", tmp_path / "report")
    expected = compute_metrics(d, e_err, wheels, solve, iters, status)
    for key, value in expected.items():
        assert metrics[key] == pytest.approx(value, rel=1e-6, abs=1e-9), key
    assert metrics["error_source"] == "ground_truth" and metrics["solver_failures"] == 1
    saved = json.loads((tmp_path / "report" / "metrics.json").read_text())
    assert saved["lateral_error_max_m"] == pytest.approx(metrics["lateral_error_max_m"])
    for png in ("errors.png", "wheel_angles.png", "solver.png", "speed.png", "trajectory.png"):
        assert (tmp_path / "report" / png).stat().st_size > 1000


def test_report_keeps_ground_truth_errors_when_a_truth_sample_is_lost(ros, tmp_path):
    d, e_err, wheels, solve, iters, status = _synthetic_run(ros, tmp_path / "bag", truth_gaps=(57,))
    metrics = report(tmp_path / "bag", tmp_path / "report")
    keep = np.arange(d.size) != 57
    expected = compute_metrics(d[keep], e_err[keep], wheels[keep], solve[keep], iters[keep],
                               [st for k, st in enumerate(status) if keep[k]])
    assert metrics["error_source"] == "ground_truth"
    assert metrics["ground_truth_missing_steps"] == 1
    assert metrics["lateral_error_max_m"] == pytest.approx(expected["lateral_error_max_m"], rel=1e-6)
    assert metrics["heading_error_median_deg"] == pytest.approx(expected["heading_error_median_deg"], rel=1e-6)


def test_report_cli_exit_code_on_a_missing_bag(tmp_path):
    from awoisv_ros.bag.report import main
    assert main([str(tmp_path / "nothing")]) == 2


def test_recorder_node_records_raw_messages_and_the_latched_path(ros, tmp_path):
    test = ros.node("bag_test")
    path_pub = qos.publisher(test, qos.REFERENCE_PATH)
    from nav_msgs.msg import Path
    latched = Path()
    latched.header.frame_id = "odom"
    path_pub.publish(latched)                       # published before the recorder exists
    rec = ros.add(RecorderNode(context=ros.context, parameter_overrides=[
        Parameter("bag_path", value=str(tmp_path / "rec")),
        Parameter("topics", value=[qos.STEER_CMD, qos.REFERENCE_PATH]),
        Parameter("metadata", value=["scenario=case1", "controller=ltvmpc"])]))
    steer = qos.publisher(test, qos.STEER_CMD)
    ros.wait_matched(steer)
    for k in range(10):
        steer.publish(cv.vector3_msg(cv.stamp_from_ns(k * 20_000_000), 0.01 * k, -0.02 * k))
        ros.spin_for(0.02)
    assert ros.spin_until(lambda: rec.bag.counts[qos.STEER_CMD] == 10 and rec.bag.counts[qos.REFERENCE_PATH] == 1)
    rec.close()
    run = read_run(tmp_path / "rec")
    assert run.metadata == {"scenario": "case1", "controller": "ltvmpc"}
    steer_rows = run.get(qos.STEER_CMD)
    np.testing.assert_allclose(steer_rows["x"], 0.01 * np.arange(10))
    np.testing.assert_allclose(steer_rows["y"], -0.02 * np.arange(10))
    assert run.path_xy is not None and run.path_xy.shape == (0,)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_recorder_process_closes_the_bag_on_signal(tmp_path, sig, ros, collect, diags):
    bag = tmp_path / "sig"
    diag = collect(ros.node("signal_test"), qos.DIAGNOSTICS)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(DOMAIN_ID))
    proc = subprocess.Popen([sys.executable, "-m", "awoisv_ros.nodes.recorder", "--ros-args",
                             "-p", f"bag_path:={bag}"], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        # ready signal: the recorder's periodic status arrives once its process spins
        assert ros.spin_until(lambda: diags(diag, "recorder: recording"), 60.0), "recorder never reported"
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=60)     # closing the bag can take long on a loaded machine
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out.decode()
    assert b"bag closed" in out
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    run = read_run(bag)                               # summary written: the MCAP file reads back
    assert qos.DIAGNOSTICS in {t["topic_metadata"]["name"] for t in meta["topics_with_message_count"]}
    assert isinstance(run.counts, dict)
