"""awoisv-sim and awoisv-cases: outputs of short runs, argument errors, run planning, paper comparison."""
import csv
import json
import math
import subprocess
import sys

import pytest

from awoisv_ros.closed_loop import cases, cli, plots

METRIC_KEYS = ("lateral_error_max_m", "lateral_error_median_m", "lateral_error_rms_m",
               "heading_error_max_deg", "heading_error_median_deg", "heading_error_rms_deg",
               "input_smoothness_sigma_avg", "solve_time_median_ms", "solve_time_p99_ms", "solve_time_max_ms",
               "iterations_median", "iterations_max", "solver_failures")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _is_png(path):
    return path.is_file() and path.read_bytes()[:8] == PNG_MAGIC


def test_sim_writes_timeseries_metrics_and_figures(tmp_path):
    out = tmp_path / "run"
    rc = cli.main(["--scenario", "case1", "--speed", "8", "--controller", "ft-ltvmpc", "--out", str(out),
                   "--duration", "3", "--quiet"])
    assert rc == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for key in METRIC_KEYS:
        assert math.isfinite(metrics[key]), key
    assert metrics["controller"] == "ft-ltvmpc" and metrics["scenario"] == "case1"
    assert metrics["speed_mps"] == 8.0
    assert metrics["duration_s"] == pytest.approx(3.0, abs=0.05)
    with open(out / "timeseries.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == metrics["samples"] == 150
    assert {"t", "d", "e_psi", "e_psi_ref", "beta", "r", "delta_cmd_0", "delta_act_7", "status"} <= set(rows[0])
    for name in plots.RUN_FIGURES:
        assert _is_png(out / f"{name}.png"), name


def test_no_plots_writes_tables_only(tmp_path):
    out = tmp_path / "run"
    assert cli.main(["--scenario", "case3", "--controller", "ltvmpc", "--out", str(out), "--duration", "0.6",
                     "--quiet", "--no-plots"]) == 0
    assert (out / "metrics.json").is_file() and (out / "timeseries.csv").is_file()
    assert not list(out.glob("*.png"))
    assert cases.main(["--out", str(tmp_path / "cases"), "--quick", "--cases", "3", "--duration", "0.6",
                       "--quiet", "--no-plots"]) == 0
    assert (tmp_path / "cases" / "results.md").is_file()
    assert not list((tmp_path / "cases").rglob("*.png"))


HEAVY_MODULES = ("matplotlib", "casadi", "numba", "scipy.interpolate", "scipy.signal", "rclpy", "dask")


@pytest.mark.parametrize("module", ["awoisv_ros.closed_loop.cli", "awoisv_ros.closed_loop.cases",
                                    "awoisv_ros.closed_loop.bench"])
def test_cli_modules_import_no_heavy_library(module):
    """CLI start-up: plotting, casadi, numba, scipy's interpolation, ROS and dask load only where used."""
    code = f"import sys, {module}; print(','.join(m for m in {HEAVY_MODULES!r} if m in sys.modules))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "", f"{module} imports {loaded} at start-up"


@pytest.mark.parametrize("args, message", [
    (["--scenario", "case9"], "unknown scenario"),
    (["--scenario", "case1", "--controller", "pid"], "unknown controller"),
    (["--scenario", "case1", "--speed", "0"], "--speed"),
    (["--scenario", "case1", "--speed", "-2"], "--speed"),
    (["--scenario", "case1", "--speed", "fast"], "--speed"),
    (["--scenario", "case1", "--duration", "0"], "--duration"),
    (["--scenario", "case1", "--duration", "0.3"], "25 control steps"),
    (["--scenario", "case1", "--seed", "-1"], "--seed"),
    (["--scenario", "case1", "--plant-config", "/nonexistent/plant.yaml"], "cannot read plant file"),
])
def test_sim_bad_arguments_exit_2_with_message(tmp_path, capsys, args, message):
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as exc:
        cli.main(args + ["--out", str(out)])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cases_quick_writes_results_and_figures(tmp_path):
    rc = cases.main(["--out", str(tmp_path), "--quick", "--duration", "0.6", "--quiet", "--jobs", "2"])
    assert rc == 0
    with open(tmp_path / "results.csv") as fh:
        rows = {(int(r["case"]), r["run"]): r for r in csv.DictReader(fh)}
    assert set(rows) == {(1, "ft-ltvmpc_v8"), (2, "ltvmpc"), (2, "cmpc"), (3, "ltvmpc"), (3, "ft-ltvmpc")}
    assert all(r["status"] == "ok" for r in rows.values())
    assert rows[(1, "ft-ltvmpc_v8")]["paper_lateral_error_max_m"] == "<= 0.15"
    assert rows[(1, "ft-ltvmpc_v8")]["paper_heading_error_max_deg"] == "<= 7"
    assert rows[(2, "cmpc")]["paper_solve_time_max_ms"] == "< 20"
    ft, base = rows[(3, "ft-ltvmpc")], rows[(3, "ltvmpc")]
    assert ft["paper_lateral_median_change_vs_ltvmpc_pct"] == "~ -61.3"
    expected = 100 * (float(ft["lateral_error_median_m"]) / float(base["lateral_error_median_m"]) - 1)
    assert float(ft["lateral_median_change_vs_ltvmpc_pct"]) == pytest.approx(expected, rel=1e-4, abs=1e-3)
    text = (tmp_path / "results.md").read_text()
    assert "quick run" in text and "## Paper vs ours" in text and "~ -37.9" in text
    expected_figures = {1: ("reference_path", "heading_tracking", "errors", "beta_r"),
                        2: ("heading_tracking", "errors", "solve_times"),
                        3: ("reference_path", "paths", "errors", "error_boxes", "yaw_rate", "wheel_angles", "solver")}
    for case, names in expected_figures.items():
        for name in names:
            assert _is_png(tmp_path / f"case{case}" / f"{name}.png"), (case, name)
    for case, run in rows:
        run_dir = tmp_path / f"case{case}" / run
        assert (run_dir / "timeseries.csv").is_file() and _is_png(run_dir / "errors.png")
        assert json.loads((run_dir / "metrics.json").read_text())["samples"] == int(rows[(case, run)]["samples"])


def test_plan_follows_the_papers_cases():
    full = cases.plan_runs([1, 2, 3])
    by_case = {c: [s for s in full if s.case == c] for c in (1, 2, 3)}
    assert [(s.controller, s.speed) for s in by_case[1]] == [("ft-ltvmpc", v) for v in (2.0, 4.0, 6.0, 8.0)]
    assert sorted(s.controller for s in by_case[2]) == sorted(["cmpc", "nmpc", "ltvmpc", "t-ltvmpc", "ft-ltvmpc"])
    assert {s.speed for s in by_case[2]} == {5.0}
    assert [s.controller for s in by_case[3]] == ["ltvmpc", "t-ltvmpc", "ft-ltvmpc"]
    assert all(s.speed is None and s.duration is None for s in by_case[3])
    quick = cases.plan_runs([1, 2, 3], quick=True)
    assert [(s.case, s.controller) for s in quick] == [(1, "ft-ltvmpc"), (2, "ltvmpc"), (2, "cmpc"),
                                                       (3, "ltvmpc"), (3, "ft-ltvmpc")]
    assert {s.duration for s in quick} == {cases.QUICK_DURATION}


def _outcome(case, controller, **metrics):
    spec = cases.RunSpec(case, f"case{case}", controller, 5.0 if case == 2 else None, None)
    return cases.RunOutcome(spec, "ok", metrics=dict(metrics))


def test_derived_changes_and_verdicts():
    base = dict(lateral_error_median_m=0.2, heading_error_median_deg=4.0, input_smoothness_sigma_avg=0.04,
                step_time_median_ms=2.0)
    outcomes = [_outcome(3, "ltvmpc", **base),
                _outcome(3, "t-ltvmpc", **dict(base, lateral_error_median_m=0.05, input_smoothness_sigma_avg=0.08)),
                _outcome(3, "ft-ltvmpc", **dict(base, heading_error_median_deg=2.0, input_smoothness_sigma_avg=0.02))]
    cases.add_derived(outcomes)
    _, t, ft = (o.metrics for o in outcomes)
    assert t["lateral_median_change_vs_ltvmpc_pct"] == pytest.approx(-75.0)
    assert t["heading_median_change_vs_ltvmpc_pct"] == pytest.approx(0.0)
    assert ft["heading_median_change_vs_ltvmpc_pct"] == pytest.approx(-50.0)
    assert ft["smoothness_change_vs_t_ltvmpc_pct"] == pytest.approx(-75.0)
    assert "lateral_median_change_vs_ltvmpc_pct" not in outcomes[0].metrics
    assert "step_time_ratio_to_nmpc" not in ft  # no NMPC run
    bound = cases.Claim(1, "ft-ltvmpc", "lateral_error_max_m", "<=", 0.15, 8.0)
    assert cases.verdict(bound, 0.15) == "met" and cases.verdict(bound, 0.151) == "not met"
    assert cases.verdict(cases.Claim(2, "cmpc", "solve_time_max_ms", "<", 20.0), 20.0) == "not met"
    assert cases.verdict(cases.Claim(3, "ltvmpc", "input_smoothness_sigma_avg", "~", 0.04), 0.02) == "ours/paper = 0.50"
    assert cases.verdict(bound, None) == "n/a"
    assert cases.controller_key("C-MPC") == "cmpc" and cases.controller_key("FT-LTVMPC") == "ft-ltvmpc"
    with pytest.raises(ValueError, match="unknown controller"):
        cases.controller_key("PID")


@pytest.mark.parametrize("args", [["--cases", "4"], ["--jobs", "0"], ["--duration", "-1"],
                                  ["--duration", "0.3"]])
def test_cases_bad_arguments_exit_2(tmp_path, capsys, args):
    with pytest.raises(SystemExit) as exc:
        cases.main(["--out", str(tmp_path / "never")] + args)
    assert exc.value.code == 2
    assert capsys.readouterr().err
    assert not (tmp_path / "never").exists()


@pytest.mark.parametrize("error, status", [(ModuleNotFoundError("No module named 'casadi'"), "skipped"),
                                           (RuntimeError("plant diverged"), "failed")])
def test_cases_record_broken_runs_and_carry_on(tmp_path, monkeypatch, error, status):
    def broken(*args, **kwargs):
        raise error
    monkeypatch.setattr(cases, "run_and_write", broken)
    rc = cases.main(["--out", str(tmp_path), "--quick", "--cases", "2", "--quiet"])
    assert rc == (1 if status == "failed" else 0)
    with open(tmp_path / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["run"] for r in rows] == ["ltvmpc", "cmpc"]
    assert all(r["status"] == status and str(error) in r["reason"] for r in rows)
    assert f"{status}: {type(error).__name__}" in (tmp_path / "results.md").read_text()
