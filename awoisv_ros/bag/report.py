"""`awoisv-report BAG`: metrics.json (the offline closed loop's keys) and PNG plots from a HIL bag.

Control steps are the cycles with a controller status on /awoisv/mpc_status. Errors follow the
offline closed loop (awoisv_ros.closed_loop): the true state (/awoisv/ground_truth) projected on
the scenario's reference path, heading error = e_psi - e_psi_ref(s) wrapped; the steps end where
the scenario's stop rule (or the run's duration) ends the offline run. Steps whose ground-truth
sample was lost (best-effort QoS) are left out and counted (`ground_truth_missing_steps`) as long
as at least TRUTH_COVERAGE of the steps have one (the smoothness window then spans the gap).
Otherwise, or without a known scenario, the measured Frenet state the reference horizon carries
and its e_psi_ref are used instead (`error_source` says which). Metrics come from
awoisv_ros.metrics.compute_metrics.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from ..frenet import load_scenario
from ..metrics import compute_metrics
from .reader import BagRun, read_run
from .recover import BagError

NS = 1e-9
TRUTH_COVERAGE = 0.99  # fraction of the control steps that must have a ground-truth sample
MIN_SIDESLIP_SPEED = 0.1  # m/s: below this the sideslip angle of the true velocity is not plotted


def _scenario_from(run: BagRun, name: str | None, speed: float | None):
    name = name or run.metadata.get("scenario")
    if not name:
        return None
    if speed is None and run.metadata.get("speed"):
        speed = float(run.metadata["speed"]) or None
    return load_scenario(name, speed=speed)


def step_table(run: BagRun, scenario=None, duration: float | None = None) -> dict:
    """Per-control-step arrays: t (s from the first step), lateral/heading error, wheel commands,
    solver figures, statuses, true pose and speed where available."""
    status = run.get("/awoisv/mpc_status")
    wheels = run.get("/awoisv/wheel_cmd")
    if status is None or wheels is None or len(status) == 0:
        raise ValueError(f"{run.path}: no /awoisv/mpc_status or /awoisv/wheel_cmd messages")
    stamps = np.unique(status.stamp_ns)
    stamps = stamps[wheels.has(stamps)]
    truth = run.get("/awoisv/ground_truth")
    covered = truth.has(stamps) if truth is not None else np.zeros(stamps.size, dtype=bool)
    use_truth = scenario is not None and stamps.size > 0 and covered.mean() >= TRUTH_COVERAGE
    source = "ground_truth" if use_truth else "measured"
    t0_ns = stamps[0] if stamps.size else 0          # time origin: the first control step
    uncovered = stamps[~covered] if use_truth else stamps[:0]
    if use_truth:
        stamps = stamps[covered]
    if not use_truth:
        horizon = run.get("/awoisv/reference_horizon")
        if horizon is None:
            raise ValueError(f"{run.path}: neither ground truth with a scenario nor measured Frenet state")
        stamps = stamps[horizon.has(stamps)]
    t = (stamps - t0_ns) * NS
    out = {"t": t, "stamp_ns": stamps, "error_source": source}
    if use_truth:
        tr = truth.at(stamps)
        path = scenario.path
        s_hint = scenario.initial.s
        s_true, d, e = (np.empty(stamps.size) for _ in range(3))
        for i, (x, y, yaw) in enumerate(zip(tr["x"], tr["y"], tr["yaw"])):
            s_hint, d[i], e[i] = path.frenet_state(float(x), float(y), float(yaw), s_hint)
            s_true[i] = s_hint
        e_ref = np.asarray(path.e_psi_ref_at(s_true), dtype=float)
        keep = np.ones(stamps.size, dtype=bool)
        finished = [scenario.finished(s, tt) for s, tt in zip(s_true, t)]
        if any(finished):
            keep[int(np.argmax(finished)):] = False
        out.update(s=s_true, lateral=d, e_psi=e, e_psi_ref=e_ref, x=tr["x"], y=tr["y"],
                   v=np.copysign(np.hypot(tr["vx"], tr["vy"]), tr["vx"]))
    else:
        hz = horizon.at(stamps)
        if np.isnan(hz["measured_d"]).any():
            raise ValueError(f"{run.path}: /awoisv/reference_horizon carries no measured Frenet state "
                             "(point 0's effort) and there is no ground truth with a scenario")
        keep = np.ones(stamps.size, dtype=bool)
        out.update(s=hz["measured_s"], lateral=hz["measured_d"], e_psi=hz["measured_e_psi"],
                   e_psi_ref=hz["e_psi_ref"], v=hz["measured_v"])
    out["heading_error"] = np.remainder(out["e_psi"] - out["e_psi_ref"] + math.pi, 2 * math.pi) - math.pi
    if duration is not None:
        keep &= t < duration - 1e-9
    st = status.at(stamps)
    out.update(wheel_cmd=np.asarray(wheels.at(stamps)["position"], dtype=float), status=st["status"],
               iterations=st["iterations"], solve_time_s=st["solve_time_s"], step_time_s=st["step_time_s"])
    speed = run.get("/awoisv/speed_cmd")
    if speed is not None and np.all(speed.has(stamps)):
        out["v_cmd"] = speed.at(stamps)["x"]
    kept_until = stamps[keep][-1] if np.any(keep) else t0_ns - 1
    out["ground_truth_missing_steps"] = int(np.count_nonzero(uncovered <= kept_until))  # within the kept span
    return {k: (v[keep] if isinstance(v, np.ndarray) and v.shape[:1] == keep.shape else v) for k, v in out.items()}


def bag_metrics(run: BagRun, steps: dict) -> dict:
    metrics = compute_metrics(steps["lateral"], steps["heading_error"], steps["wheel_cmd"],
                              steps["solve_time_s"], steps["iterations"], list(steps["status"]),
                              heading_reference_rad=steps["e_psi_ref"], times_s=steps["t"])
    plant = [d for d in run.diagnostics if d[1].startswith("plant_simulator")]
    last_plant = plant[-1][4] if plant else {}
    errors = sorted({f"{name}: {msg}" for _, name, level, msg, _ in run.diagnostics if level == 2})
    metrics.update(error_source=steps["error_source"],
                   ground_truth_missing_steps=steps["ground_truth_missing_steps"],
                   duration_s=float(steps["t"][-1]) if steps["t"].size else 0.0,
                   step_time_median_ms=float(np.median(steps["step_time_s"]) * 1e3),
                   step_time_p99_ms=float(np.percentile(steps["step_time_s"], 99) * 1e3),
                   dropped_periods=int(last_plant.get("missed_periods", 0)) if last_plant else None,
                   ecu_timeouts=int(last_plant.get("timeouts", 0)) if last_plant else None,
                   error_diagnostics=errors, scenario=run.metadata.get("scenario"),
                   controller=run.metadata.get("controller"), bag=str(run.path))
    return metrics


def _columns_at(series, stamps_ns, *keys):
    """The columns `keys` of `series` at the steps' stamps, or None when any stamp is missing."""
    if series is None or stamps_ns.size == 0 or not np.all(series.has(stamps_ns)):
        return None
    rows = series.at(stamps_ns)
    return [np.asarray(rows[k], dtype=float) for k in keys]


def run_data(run: BagRun, steps: dict, scenario=None, label: str = ""):
    """plotting.RunData of a bag: the step table plus the commanded inputs (/awoisv/steer_cmd), the
    actual wheel angles (/awoisv/wheel_state) and the true sideslip and yaw rate
    (/awoisv/ground_truth) at the control steps' stamps, where the bag holds them for every step."""
    from ..plotting import CONTROL_PERIOD_S, RunData  # matplotlib only when plotting

    stamps = steps["stamp_ns"]
    series = {"t": steps["t"], "d": steps["lateral"], "heading_error": steps["heading_error"],
              "e_psi": steps["e_psi"], "e_psi_ref": steps["e_psi_ref"], "s": steps["s"], "v": steps["v"],
              "wheel_cmd": steps["wheel_cmd"], "solve_time_s": steps["solve_time_s"],
              "step_time_s": steps["step_time_s"], "iterations": steps["iterations"]}
    for key in ("x", "y"):
        if key in steps:
            series[key] = steps[key]
    if "v_cmd" in steps:
        series["v_ref"] = steps["v_cmd"]
    notes = []
    inputs = _columns_at(run.get("/awoisv/steer_cmd"), stamps, "x", "y")
    if inputs is not None:
        series["theta_R"], series["beta_R"] = inputs
    actual = _columns_at(run.get("/awoisv/wheel_state"), stamps, "position")
    if actual is not None and actual[0].shape == steps["wheel_cmd"].shape:
        series["wheel_actual"] = actual[0]
    else:
        notes.append("actual wheel angles: /awoisv/wheel_state missing at some control steps")
    truth = _columns_at(run.get("/awoisv/ground_truth"), stamps, "vx", "vy", "r")
    if truth is not None:
        vx, vy, r = truth
        series["beta"] = np.where(np.hypot(vx, vy) > MIN_SIDESLIP_SPEED, np.arctan2(vy, vx), np.nan)
        series["r"] = r
    period = float(np.median(np.diff(steps["t"]))) if steps["t"].size > 1 else CONTROL_PERIOD_S
    return RunData(series, scenario=run.metadata.get("scenario") or (scenario.name if scenario else ""),
                   controller=run.metadata.get("controller", ""), label=label,
                   path=scenario.path if scenario is not None else None,
                   path_xy=run.path_xy, control_period_s=round(period, 4), source=str(run.path), notes=notes)


BAG_FIGURES = ("trajectory", "errors", "heading", "inputs", "wheel_angles", "solver", "speed", "error_boxes")


def plot(run: BagRun, steps: dict, out_dir: Path, scenario=None) -> list[Path]:
    """The report's figures (BAG_FIGURES .png) in out_dir; `scenario` gives the reference path and
    its motion-mode segments (else the bag's /awoisv/reference_path is drawn)."""
    from .. import plotting

    data = run_data(run, steps, scenario)
    runs = [data]
    builders = {"trajectory": lambda: plotting.trajectory_figure(runs),
                "errors": lambda: plotting.errors_figure(runs), "heading": lambda: plotting.heading_figure(runs),
                "inputs": lambda: plotting.inputs_figure(runs), "wheel_angles": lambda: plotting.wheels_figure(data),
                "solver": lambda: plotting.solver_figure(runs), "speed": lambda: plotting.speed_figure(runs),
                "error_boxes": lambda: plotting.error_boxes_figure(runs)}
    if data.xy() is None and data.reference_xy() is None:
        builders.pop("trajectory")
    return [plotting.save(build(), Path(out_dir) / f"{name}.png") for name, build in builders.items()]


def report(bag: str | Path, out_dir: str | Path | None = None, scenario: str | None = None,
           speed: float | None = None, duration: float | None = None, plots: bool = True) -> dict:
    """Write metrics.json (and PNG plots) for `bag` into out_dir (default: <bag>/../report)."""
    run = read_run(bag)
    scen = _scenario_from(run, scenario, speed)
    if duration is None and run.metadata.get("duration"):
        duration = float(run.metadata["duration"]) or None
    steps = step_table(run, scen, duration)
    metrics = bag_metrics(run, steps)
    if run.unfinished:
        metrics["bag_unfinished"] = run.unfinished
    out = Path(out_dir) if out_dir else Path(bag).resolve().parent / "report"
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    if plots:
        metrics["plots"] = [p.name for p in plot(run, steps, out, scen)]
    return metrics


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="awoisv-report", description=__doc__.splitlines()[0])
    ap.add_argument("bag", help="rosbag2 directory written by the recorder")
    ap.add_argument("--out", help="output directory (default: <bag>/../report)")
    ap.add_argument("--scenario", help="scenario name/file (default: from the bag metadata)")
    ap.add_argument("--speed", type=float, help="scenario speed override (default: from the bag metadata)")
    ap.add_argument("--duration", type=float, help="only the first DURATION s (default: from the bag metadata)")
    ap.add_argument("--no-plots", action="store_true", help="write metrics.json only, no figures")
    args = ap.parse_args(argv)
    try:
        metrics = report(args.bag, args.out, args.scenario, args.speed, args.duration, not args.no_plots)
    except BagError as exc:
        print(f"awoisv-report: {exc} (a bag left by a killed recorder or a full disk: "
              f"awoisv-bag-reindex {args.bag})", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"awoisv-report: {exc}", file=sys.stderr)
        return 2
    if metrics.get("bag_unfinished"):
        print(f"awoisv-report: warning: {args.bag}: {metrics['bag_unfinished']}", file=sys.stderr)
    keys = ("lateral_error_median_m", "lateral_error_max_m", "heading_error_median_deg",
            "heading_error_max_deg", "solve_time_median_ms", "solver_failures", "samples")
    print(json.dumps({k: metrics[k] for k in keys}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
