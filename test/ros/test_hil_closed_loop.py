"""Multi-process HIL runs (every node its own process, DDS + CAN inside a private network namespace).

Skipped unless AWOISV_PRIVATE_NETNS=1 (`make test` runs the suite under tools/in_private_netns.sh).
1. Case 3, first 15 s, sim time: the run finishes cleanly (no orphans, no leftover shared memory)
   and agrees with the offline closed loop (awoisv_ros.closed_loop) on the same scenario time.
   Tolerances: the two loops differ by CAN quantisation (0.01 deg, 0.01 m/s), the ECU's speed loop
   (ramped set-point, no acceleration feed-forward), the wheel-rate limiter of wheel_angles and the
   OSQP wall-time cap (timing-dependent iterates in both): error and smoothness metrics within 15 %
   (plus 5 mm / 0.05 deg absolute), the same number of steps. Travelled distance within 5 %: without
   the offline loop's acceleration feed-forward (not on the CAN link) the ECU's PI speed loop lags
   the 0.5 m/s^2 ramp by about a / kp = 0.5 / 4 = 0.125 m/s, about 3 % of the distance.
2. A node killed mid-run is reported and the rest keep the safe state: the vehicle stops.
"""
import os
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.skipif(os.environ.get("AWOISV_PRIVATE_NETNS") != "1",
                                reason="multi-process ROS test: needs a private network namespace")

pytest.importorskip("rclpy")

from awoisv_ros.bag.reader import read_run  # noqa: E402
from awoisv_ros.bag.report import step_table  # noqa: E402
from awoisv_ros.closed_loop.runner import simulate  # noqa: E402
from awoisv_ros.frenet import load_scenario  # noqa: E402
from awoisv_ros.hil.processes import SHM_DIR, _in_use  # noqa: E402
from awoisv_ros.hil.runner import HilOptions, run_hil  # noqa: E402

DURATION = 15.0
RELATIVE = 0.15
ABSOLUTE = {"_m": 0.005, "_deg": 0.05}


def _no_process_mentions(text: str) -> bool:
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                if text.encode() in Path(f"/proc/{entry}/cmdline").read_bytes():
                    return False
            except OSError:
                continue
    return True


@pytest.fixture(scope="module")
def case3_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("hil")
    hil = run_hil(HilOptions(scenario="case3", duration=DURATION, out=str(out), domain_id=81), log=lambda *a: None)
    offline = simulate(load_scenario("case3"), "ft-ltvmpc", duration=DURATION, progress=False)
    return hil, offline


def test_hil_run_finishes_cleanly(case3_runs):
    hil, _ = case3_runs
    assert hil.mode == "netns"
    assert hil.finished and not hil.deaths and hil.errors == [], (hil.deaths, hil.errors)
    assert set(hil.exit_codes) == {"recorder", "path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge",
                                   "plant_simulator"}
    assert all(code == 0 for code in hil.exit_codes.values()), hil.exit_codes
    assert _no_process_mentions(hil.run_dir)                      # no orphans
    used = _in_use()
    assert hil.shm_seen and not [n for n in hil.shm_seen if (SHM_DIR / n).exists() and n not in used]
    assert hil.plant["missed_periods"] == 0 and hil.plant["timeouts"] == 0
    assert hil.plant["bad_checksum"] == hil.plant["bad_counter"] == 0
    run = read_run(hil.bag)
    for topic in ("/odom", "/awoisv/ground_truth", "/awoisv/reference_horizon",
                  "/awoisv/steer_cmd",
                  "/awoisv/wheel_cmd", "/awoisv/mpc_status", "/clock"):
        assert run.counts.get(topic, 0) >= DURATION / 0.02, topic
    assert run.counts["/awoisv/reference_path"] == 1
    assert (Path(hil.run_dir) / "report" / "metrics.json").is_file()


def test_hil_case3_agrees_with_the_offline_closed_loop(case3_runs):
    hil, offline = case3_runs
    m_hil, m_off = hil.metrics, offline.metrics
    assert m_hil["error_source"] == "ground_truth"  # errors from the true state, as offline
    assert m_hil["samples"] == m_off["samples"] == round(DURATION / 0.02)
    for key in ("lateral_error_median_m", "lateral_error_rms_m", "lateral_error_max_m",
                "heading_error_median_deg", "heading_error_rms_deg", "heading_error_max_deg",
                "input_smoothness_sigma_avg"):
        absolute = next((v for suffix, v in ABSOLUTE.items() if key.endswith(suffix)), 0.0)
        assert m_hil[key] == pytest.approx(m_off[key], rel=RELATIVE, abs=absolute), \
            f"{key}: HIL {m_hil[key]:.4g}, offline {m_off[key]:.4g}"
    assert abs(m_hil["solver_failures"] - m_off["solver_failures"]) <= 2
    steps = step_table(read_run(hil.bag), load_scenario("case3"), DURATION)
    assert steps["s"][-1] == pytest.approx(offline.series["s"][-1], rel=0.05)


def test_killed_node_is_reported_and_the_vehicle_stops_safely(tmp_path):
    result = run_hil(HilOptions(scenario="case3", duration=12.0, out=str(tmp_path), domain_id=82, can="inprocess",
                                kill=("mpc_solver", 6.0), failure_grace=6.0), log=lambda *a: None)
    assert result.mode == "inprocess"
    assert [d["process"] for d in result.deaths] == ["mpc_solver"] and result.deaths[0]["exit_code"] == -9
    assert not result.ok
    run = read_run(result.bag)
    diag = {(name, msg) for _, name, level, msg, _ in run.diagnostics if level == 2}
    assert any(name.startswith("hil_runner") and "mpc_solver" in msg for name, msg in diag)
    assert any(name.startswith("can_bridge") and "stale" in msg for name, msg in diag)
    truth = run.get("/awoisv/ground_truth")
    t = (truth.stamp_ns - truth.stamp_ns[0]) * 1e-9
    v = np.hypot(truth["vx"], truth["vy"])
    assert v[np.searchsorted(t, 5.5)] > 1.0                      # moving before the kill
    assert v[-1] < 0.05                                         # stopped in the safe state
    held = run.get("/awoisv/wheel_cmd")["position"][-1]        # last command before the kill
    np.testing.assert_allclose(run.get("/awoisv/wheel_state")["position"][-1], held, atol=0.01)  # wheels held
    assert _no_process_mentions(result.run_dir)
    assert any(n.startswith("fastrtps_") for n in result.removed_shm)   # the killed node's segments


def test_real_time_run_is_paced_by_the_wall_clock_and_logs_latency(tmp_path):
    result = run_hil(HilOptions(scenario="case3", duration=4.0, realtime=True, out=str(tmp_path), domain_id=83,
                                report=False), log=lambda *a: None)
    assert result.finished and not result.deaths, (result.deaths, result.errors)
    assert all(code == 0 for code in result.exit_codes.values())
    plant = result.plant
    assert plant["time_mode"] == "realtime"
    assert 0.5 <= plant["real_time_factor"] <= 1.02        # never faster than real time
    assert result.latency["samples"] >= 100                 # odometry stamp -> DriveCmd sent, per cycle
    assert 0.0 < result.latency["median_ms"] < 200.0
    # the tracker's processes run under SCHED_FIFO where permitted (root here), else normally
    assert result.tracker_scheduling == ("SCHED_FIFO 10" if os.geteuid() == 0 else "normal")
    # and the plant below it (its own real-time target on a bench)
    assert result.plant_scheduling == ("SCHED_FIFO 5" if os.geteuid() == 0 else "normal")


def test_composed_tracker_run_starts_without_waiting_out_the_startup_timeout(tmp_path):
    """The plant waits for the recorder on the tracker topics; composed nodes subscribe to each
    other in-process, so only the recorder shows on DDS: the run must not stall at the start."""
    result = run_hil(HilOptions(scenario="case3", duration=3.0, out=str(tmp_path), domain_id=84, report=False,
                                compose_tracker=True), log=lambda *a: None)
    assert result.finished and not result.deaths, (result.deaths, result.errors)
    assert set(result.exit_codes) == {"recorder", "tracker", "plant_simulator"}
    plant_log = (Path(result.run_dir) / "logs" / "plant_simulator.log").read_text()
    assert "startup_timeout" not in plant_log
    run = read_run(result.bag)
    samples = run.counts["/odom"]
    assert samples >= 3.0 / 0.02
    for topic in ("/awoisv/reference_horizon", "/awoisv/steer_cmd", "/awoisv/wheel_cmd"):
        assert run.counts.get(topic, 0) >= samples - 1, topic  # recorded from the first period on
