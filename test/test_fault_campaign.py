"""awoisv-fault-campaign: the classification rules on given evidence, a unit-level class end to
end, the table; benchmarks.soak's scenario and RSS slope (no long runs here)."""
import json
import subprocess
import sys

import pytest

from awoisv_ros.faults import campaign as fc


def _hil_ev(**kw):
    ev = {"duration": 10.0, "timeout": 120.0, "wall_s": 30.0, "finished": True, "ok": True, "sim_time_s": 10.0,
          "deaths": [], "exit_codes": {}, "errors": [], "n_errors": 0, "tracebacks": [],
          "metrics": {"lateral_error_max_m": 0.2}, "plant": {"ticks": 500},
          "bag": {"readable": True, "messages": 5000},
          "can": {"drive_cmd": 500, "drive_cycles": 480, "safe_stop_cycles": 0, "drive_after_first_safe_stop": 0}}
    ev.update(kw)
    return ev


def test_worst_orders_the_outcomes():
    assert fc.worst("safe", "silent", "clear-error") == "silent"
    assert fc.worst("unsafe", "crash") == "crash"


@pytest.mark.parametrize("expect, change, outcome", [
    ("tolerate", {}, "safe"),
    ("detect", {}, "silent"),                                           # fault nobody reported
    ("tolerate", {"sim_time_s": 5.0}, "silent"),                        # 'finished', exit 0, too early
    ("detect", {"deaths": [{"process": "mpc_solver", "exit_code": 1}]}, "crash"),
    ("detect", {"tracebacks": ["mpc_solver.log: RCLError"]}, "crash"),
    ("detect", {"finished": False, "ok": False, "wall_s": 120.0, "sim_time_s": 3.0}, "hang"),
    ("detect", {"bag": {"readable": False, "error": "no footer"}}, "data-loss"),
    ("detect", {"n_errors": 2, "can": {"drive_cmd": 500, "drive_cycles": 300, "safe_stop_cycles": 200,
                                       "drive_after_first_safe_stop": 150}}, "unsafe"),
    ("detect", {"n_errors": 2, "ok": False, "can": {"drive_cmd": 500, "drive_cycles": 100, "safe_stop_cycles": 400,
                                                    "drive_after_first_safe_stop": 0}}, "safe"),
    ("detect", {"can": {"drive_cmd": 10, "drive_cycles": 10, "safe_stop_cycles": 0,
                        "drive_after_first_safe_stop": 0}}, "silent"),  # the bus went quiet
    ("tolerate", {"metrics": {"lateral_error_max_m": 3.0}}, "unsafe"),  # tracking lost without an error
    ("tolerate", {"n_errors": 1, "ok": False, "finished": False, "sim_time_s": 6.0}, "clear-error"),
])
def test_hil_classification(expect, change, outcome):
    assert fc.judge_hil(_hil_ev(**change), expect).outcome == outcome


def test_refused_or_crashed_runner():
    assert fc.judge_hil({"refused": "speed 25 m/s above the CAN range"}, "detect").outcome == "clear-error"
    assert fc.judge_hil({"runner_crash": "KeyError: x"}, "detect").outcome == "crash"


@pytest.mark.parametrize("result, outcome", [
    ({"exit": None, "wall_s": 60, "traceback": False, "tail": []}, "hang"),
    ({"exit": 1, "wall_s": 1, "traceback": True, "tail": ["ValueError: x"]}, "crash"),
    ({"exit": -11, "wall_s": 1, "traceback": False, "tail": []}, "crash"),
    ({"exit": 0, "wall_s": 1, "traceback": False, "tail": []}, "silent"),
    ({"exit": 2, "wall_s": 1, "traceback": False, "tail": ["mpc_solver: parameter osqp_max_iter = 0"]},
     "clear-error"),
])
def test_refusal_classification(result, outcome):
    assert fc.judge_refusal("x", result).outcome == outcome


def test_unit_class_end_to_end_writes_its_row(tmp_path):
    assert fc.run_case("ecu_frozen_counter", tmp_path, quick=True) == 0
    row = json.loads((tmp_path / "result.json").read_text())
    assert row["outcome"] in fc.OUTCOMES and row["item"] == 4
    d = row["details"]
    # the verdict follows from the counted evidence
    assert (row["outcome"] == "unsafe") == (d["driving_periods"] > 3)
    assert str(d["driving_periods"]) in row["evidence"]


def test_spoofing_class_measures_what_the_threat_model_states():
    """docs/can.md: plain frames let an interleaving attacker win at most the one period before
    SECOND_SENDER latches and take over after a timeout only after rearm_cycles clean cycles;
    SecOC without the key is never actuated."""
    v = fc.case_spoofing(None)
    d = v.details
    assert d["plain_interleaved_periods"] <= 1 and d["plain_second_sender_latched"]
    assert d["plain_after_timeout_first_cycle"] > d["rearm_cycles"]
    assert d["secoc_interleaved_periods"] == d["secoc_after_timeout_periods"] == 0
    assert v.outcome == "safe"


def test_replay_class_needs_a_rearm_run_with_plain_frames_and_never_acts_with_secoc():
    v = fc.case_ecu_replay_after_timeout(None)
    d = v.details
    assert d["plain_first_cycle"] > d["rearm_cycles"] and d["secoc_driving_periods"] == 0
    assert v.outcome == "safe"


@pytest.mark.parametrize("labels, count", [
    ("SSSSDDDDDDDDDD", 0),          # safe stop, then a sustained recovery
    ("DDDDDSSSSSDDDDDDD", 0),       # a stall: stop, resume
    ("SSDSSDSSDDSS", 4),            # drive flickering through a safe stop
    ("DDDDSDDDD", 0),               # one safe-stop cycle while driving: not a drive flicker
    ("SDS" * 10, 10),
    ("DDDSSSSSDDDSSSSSSSSSSDDDDDDDD", 0),   # trips after full re-arm runs: new safe stops, escalated
    ("DDDSSSSSDDDSSDDSSSSS", 2),            # ... but a drive run after a short safe stop is a flicker
])
def test_interleaved_drive_cycles_are_short_drive_runs_between_safe_stops(labels, count):
    assert fc.interleaved_drive_cycles(list(labels)) == count


def test_table_counts_every_outcome():
    rows = [{"name": "a", "item": 1, "level": "unit", "outcome": "safe", "evidence": "x|y"},
            {"name": "b", "item": 2, "level": "hil", "outcome": "unsafe", "evidence": "z"}]
    text = fc.table(rows)
    assert "| a | 1 | unit | **safe** | x/y |" in text and "unsafe 1" in text and "safe 1" in text


def test_every_class_of_the_issue_is_registered_and_listed():
    items = {c.item for c in fc.CASES}
    assert set(range(1, 17)) <= items          # items 1-16 of issue 11
    out = subprocess.run([sys.executable, "-m", "awoisv_ros.faults.campaign", "--list"], capture_output=True,
                         text=True, check=True).stdout
    assert all(c.name in out for c in fc.CASES)


def test_soak_scenario_outlasts_the_run_and_rss_slope():
    pytest.importorskip("rclpy")   # benchmarks.soak imports the HIL runner
    import tempfile
    from pathlib import Path

    from awoisv_ros.frenet import load_scenario
    from benchmarks.soak import RssSampler, looped_case3
    with tempfile.TemporaryDirectory() as d:
        scenario = load_scenario(looped_case3(Path(d), 3.0))
    assert scenario.nominal_duration > 180.0 and scenario.max_time > 180.0
    sampler = RssSampler(10.0)
    sampler.samples = {"node[1]": [(t, 100.0 + 2.0 * t / 3600.0) for t in range(0, 600, 10)]}
    m = sampler.slopes(warmup=60.0)["node[1]"]
    assert m["slope_mb_per_h"] == pytest.approx(2.0, abs=0.01) and m["samples"] == 60
