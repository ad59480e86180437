"""`awoisv-compare RUN_OR_BAG [RUN_OR_BAG ...] --out DIR`: overlay runs and bags in the paper's figure style.

Each input is an awoisv-sim output directory (timeseries.csv, metrics.json; also one run directory
of awoisv-cases), a rosbag2 directory written by the recorder, or an awoisv-hil run directory
(its bag/). Writes into DIR: compare.png (lateral error, heading error, theta_R, beta_R, solver
time with the control-period line, runs side by side), trajectory.png, error_boxes.png,
solver_boxes.png and summary.csv (per run: source, samples and the error and solver-time
figures of the plotted samples). Exit status 0 on success, 2 on an input it cannot read.
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from .frenet import load_scenario

SUMMARY_COLUMNS = ("label", "kind", "source", "scenario", "controller", "samples", "duration_s",
                   "lateral_error_max_m", "lateral_error_median_m", "heading_error_max_deg",
                   "heading_error_median_deg", "solve_time_median_ms", "solve_time_max_ms")


def _scenario(name: str | None, speed: float | None, notes: list):
    """The scenario by name (None with a note when it cannot be loaded: the plots then lack the reference)."""
    if not name:
        notes.append("no scenario recorded: no reference path")
        return None
    try:
        return load_scenario(name, speed=speed or None)
    except ValueError as exc:
        notes.append(f"scenario {name!r} not loadable ({exc}): no reference path")
        return None


def load_sim_dir(directory: Path, label: str = ""):
    """RunData of an awoisv-sim output directory (timeseries.csv and metrics.json)."""
    from .closed_loop.runner import SERIES
    from .plotting import RunData

    metrics = json.loads((directory / "metrics.json").read_text()) if (directory / "metrics.json").is_file() else {}
    with open(directory / "timeseries.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 2:
        raise ValueError(f"{directory / 'timeseries.csv'}: no samples")
    header, body = rows[0], rows[1:]
    missing = [k for k in ("t", "d", "heading_error") if k not in header]
    if missing:
        raise ValueError(f"{directory / 'timeseries.csv'}: missing columns {', '.join(missing)}")
    try:
        table = np.array([[float(v) for v in row[:-1]] for row in body])
    except ValueError as exc:
        raise ValueError(f"{directory / 'timeseries.csv'}: {exc}") from None
    col = {name: table[:, i] for i, name in enumerate(header[:-1])}
    series = {k: col[k] for k in SERIES if k in col}
    for key, prefix in (("wheel_cmd", "delta_cmd_"), ("wheel_actual", "delta_act_")):
        names = [h for h in header if h.startswith(prefix)]
        if names:
            series[key] = np.column_stack([col[h] for h in names])
    notes = []
    scen = _scenario(metrics.get("scenario"), metrics.get("speed_mps"), notes)
    return RunData(series, scenario=metrics.get("scenario", ""), controller=metrics.get("controller", ""),
                   label=label, path=scen.path if scen else None, source=str(directory), notes=notes)


def load_bag(bag: Path, label: str = ""):
    """RunData of a recorder bag (scenario, speed and duration from its metadata, as awoisv-report)."""
    from .bag.reader import read_run
    from .bag.report import run_data, step_table

    run = read_run(bag)
    notes = []
    meta = run.metadata
    scen = _scenario(meta.get("scenario"), float(meta["speed"]) if meta.get("speed") else None, notes)
    duration = float(meta["duration"]) if meta.get("duration") else None
    data = run_data(run, step_table(run, scen, duration or None), scen, label)
    data.notes += notes
    return data


def load(path, label: str = ""):
    """RunData of an awoisv-sim directory, a bag or an awoisv-hil run directory (ValueError otherwise)."""
    p = Path(path)
    if (p / "metadata.yaml").is_file():
        return load_bag(p, label), "bag"
    if (p / "bag" / "metadata.yaml").is_file():
        return load_bag(p / "bag", label), "bag"
    if (p / "timeseries.csv").is_file():
        return load_sim_dir(p, label), "sim"
    raise ValueError(f"{p}: neither an awoisv-sim output directory (timeseries.csv), a rosbag2 directory "
                     f"(metadata.yaml) nor an awoisv-hil run directory (bag/metadata.yaml)")


def unique_labels(runs: list, kinds: list[str]) -> None:
    """Make the legend labels distinct: append the kind (sim/bag), then a number, where they repeat."""
    for extra in (lambda r, k, i: f"{r.label} ({k})", lambda r, k, i: f"{r.label} #{i + 1}"):
        labels = [r.label for r in runs]
        for i, (run, kind) in enumerate(zip(runs, kinds)):
            if labels.count(run.label) > 1:
                run.label = extra(run, kind, i)


def summary_row(run, kind: str) -> dict:
    """SUMMARY_COLUMNS of one run, from the samples that are plotted."""
    s = run.series
    abs_d, head = np.abs(s["d"]), np.abs(s["heading_error"]) * 180.0 / np.pi
    solve = s["solve_time_s"] * 1e3 if run.has("solve_time_s") else np.array([np.nan])
    return {"label": run.label, "kind": kind, "source": run.source, "scenario": run.scenario,
            "controller": run.controller, "samples": int(abs_d.size),
            "duration_s": float(s["t"][-1] - s["t"][0]) if abs_d.size else 0.0,
            "lateral_error_max_m": float(abs_d.max()), "lateral_error_median_m": float(np.median(abs_d)),
            "heading_error_max_deg": float(head.max()), "heading_error_median_deg": float(np.median(head)),
            "solve_time_median_ms": float(np.nanmedian(solve)), "solve_time_max_ms": float(np.nanmax(solve))}


def compare(inputs: list, out_dir, labels: list[str] | None = None, x: str = "t") -> list[Path]:
    """Load every input, write the comparison figures and summary.csv into out_dir; returns the files."""
    from . import plotting

    loaded = [load(p, (labels or [])[i] if labels and i < len(labels) else "") for i, p in enumerate(inputs)]
    runs, kinds = [r for r, _ in loaded], [k for _, k in loaded]
    for run in runs:
        if run.series["t"].size == 0:
            raise ValueError(f"{run.source}: no control steps to plot")
    unique_labels(runs, kinds)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [plotting.save(plotting.compare_figure(runs, x), out / "compare.png"),
             plotting.save(plotting.trajectory_figure(runs), out / "trajectory.png"),
             plotting.save(plotting.error_boxes_figure(runs), out / "error_boxes.png"),
             plotting.save(plotting.solver_boxes_figure(runs), out / "solver_boxes.png")]
    with open(out / "summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=SUMMARY_COLUMNS)
        writer.writeheader()
        for run, kind in zip(runs, kinds):
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in summary_row(run, kind).items()})
    files.append(out / "summary.csv")
    return files


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="awoisv-compare", description=__doc__.splitlines()[0])
    p.add_argument("inputs", nargs="+", metavar="RUN_OR_BAG",
                   help="awoisv-sim output directory, rosbag2 directory or awoisv-hil run directory")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--labels", nargs="+", help="legend labels, one per input (default: controller names)")
    p.add_argument("--x", choices=("t", "s"), default="t",
                   help="abscissa: time t (default) or arc length s (runs at different speeds)")
    return p


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.labels and len(args.labels) != len(args.inputs):
        parser.error(f"--labels: {len(args.labels)} labels for {len(args.inputs)} inputs")
    try:
        files = compare(args.inputs, args.out, args.labels, args.x)
    except (ValueError, OSError) as exc:
        print(f"awoisv-compare: {exc}", file=sys.stderr)
        return 2
    print(f"awoisv-compare: {len(args.inputs)} runs -> " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
