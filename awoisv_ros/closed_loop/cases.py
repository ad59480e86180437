"""`awoisv-cases`: the paper's three closed-loop cases (Sec. 5.2-5.4) with figures and a results table.

Case 1: FT-LTVMPC on case1 at each speed of the scenario's speed_sweep (2, 4, 6, 8 m/s).
Case 2: every controller of case2 at 5 m/s.  Case 3: LTVMPC, T-LTVMPC, FT-LTVMPC on case3.
Speeds and controllers come from the scenario files (speed_sweep, controllers). Writes
DIR/caseN/<run>/ (as awoisv-sim), DIR/caseN/*.png (Figs. 9-11 in spirit), DIR/results.md and
DIR/results.csv (every run's metrics with the paper's figures next to ours where it gives them).
A run that raises is recorded as failed and the others go on (exit status 1); an ImportError (e.g.
NMPC without its module) marks the run skipped and keeps exit status 0.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from ..frenet import load_scenario
from ..metrics import CONTROLLER_DISPLAY
from .bench import machine_info
from .cli import RunSettings, add_settings_arguments, check_duration, positive_float, run_and_write, settings_from_args

DISPLAY = CONTROLLER_DISPLAY
CASE_SCENARIOS = {1: "case1", 2: "case2", 3: "case3"}
QUICK_DURATION = 7.0  # s per run in --quick
QUICK_SPEEDS = {1: (8.0,)}
QUICK_CONTROLLERS = {1: ("ft-ltvmpc",), 2: ("ltvmpc", "cmpc"), 3: ("ltvmpc", "ft-ltvmpc")}
CASE_AXIS = {1: "s", 2: "t", 3: "t"}  # case 1 compares speeds, so curves are aligned by arc length

METRIC_COLUMNS = ("lateral_error_max_m", "lateral_error_median_m", "lateral_error_rms_m",
                  "heading_error_max_deg", "heading_error_median_deg", "heading_error_rms_deg",
                  "input_smoothness_sigma_avg", "solve_time_median_ms", "solve_time_p99_ms",
                  "solve_time_max_ms", "iterations_median", "iterations_max", "solver_failures",
                  "step_time_median_ms", "step_time_p99_ms", "step_time_max_ms", "duration_s", "samples",
                  "completed")
DERIVED_COLUMNS = ("lateral_median_change_vs_ltvmpc_pct", "heading_median_change_vs_ltvmpc_pct",
                   "smoothness_change_vs_t_ltvmpc_pct", "step_time_ratio_to_nmpc")
TABLE_COLUMNS = (("|d| max (m)", "lateral_error_max_m", ".3f"), ("|d| med (m)", "lateral_error_median_m", ".3f"),
                 ("head max (deg)", "heading_error_max_deg", ".2f"),
                 ("head med (deg)", "heading_error_median_deg", ".2f"),
                 ("sigma_avg", "input_smoothness_sigma_avg", ".4f"),
                 ("solve med/max (ms)", ("solve_time_median_ms", "solve_time_max_ms"), ".2f"),
                 ("step med/max (ms)", ("step_time_median_ms", "step_time_max_ms"), ".1f"),
                 ("iter med/max", ("iterations_median", "iterations_max"), "g"),
                 ("failures", "solver_failures", "d"), ("sim (s)", "duration_s", ".1f"))


@dataclass(frozen=True)
class Claim:
    """A figure the paper reports: `relation` is '<=', '<' (bounds) or '~' (reported value)."""

    case: int
    controller: str
    key: str
    relation: str
    value: float
    speed: float | None = None   # only for case 1 (one claim per speed)

    @property
    def text(self) -> str:
        return f"{self.relation} {self.value:g}"


_CASE3 = ("ltvmpc", "t-ltvmpc", "ft-ltvmpc")
PAPER_CLAIMS = (
    Claim(1, "ft-ltvmpc", "lateral_error_max_m", "<=", 0.15, 8.0),
    Claim(1, "ft-ltvmpc", "heading_error_max_deg", "<=", 7.0, 8.0),
    *(Claim(2, c, key, "<", 20.0) for c in ("cmpc", "ltvmpc", "t-ltvmpc", "ft-ltvmpc")
      for key in ("solve_time_max_ms", "step_time_max_ms")),
    Claim(3, "t-ltvmpc", "lateral_median_change_vs_ltvmpc_pct", "~", -73.9),
    Claim(3, "t-ltvmpc", "heading_median_change_vs_ltvmpc_pct", "~", -34.8),
    Claim(3, "ft-ltvmpc", "lateral_median_change_vs_ltvmpc_pct", "~", -61.3),
    Claim(3, "ft-ltvmpc", "heading_median_change_vs_ltvmpc_pct", "~", -37.9),
    Claim(3, "ltvmpc", "input_smoothness_sigma_avg", "~", 0.0407),
    Claim(3, "t-ltvmpc", "input_smoothness_sigma_avg", "~", 0.0782),
    Claim(3, "ft-ltvmpc", "input_smoothness_sigma_avg", "~", 0.0341),
    Claim(3, "ft-ltvmpc", "smoothness_change_vs_t_ltvmpc_pct", "~", -56.4),
    *(Claim(3, c, "solve_time_median_ms", "~", 8.0) for c in _CASE3),
    *(Claim(3, c, "solve_time_max_ms", "<", 15.0) for c in _CASE3),
    *(Claim(3, c, "iterations_max", "<=", 7) for c in _CASE3),
)
PAPER_ORDER_NOTE = ("Case 2, paper (qualitative): lateral error C-MPC worst, NMPC slightly better than "
                    "LTVMPC, T-LTVMPC and FT-LTVMPC best; C-MPC heading error reaches 25 deg.")


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run of a case: speed None keeps the scenario's own speed profile."""

    case: int
    scenario: str
    controller: str
    speed: float | None
    duration: float | None

    @property
    def name(self) -> str:
        return self.controller if self.case != 1 else f"{self.controller}_v{self.speed:g}"

    @property
    def label(self) -> str:
        return f"{self.speed:g} m/s" if self.case == 1 else DISPLAY[self.controller]


@dataclass
class RunOutcome:
    spec: RunSpec
    status: str                 # ok | skipped | failed
    reason: str = ""
    result: object = None       # ClosedLoopResult when ok
    metrics: dict | None = None


def controller_key(display_name: str) -> str:
    """Controller name for make_controller from a scenario file's display name ('C-MPC' -> 'cmpc')."""
    for key, shown in DISPLAY.items():
        if display_name.lower() in (key, shown.lower()):
            return key
    raise ValueError(f"controllers: unknown controller {display_name!r} (known: {', '.join(DISPLAY.values())})")


def plan_runs(cases, quick: bool = False, duration: float | None = None) -> list[RunSpec]:
    """Run list of the selected cases; --quick uses the QUICK_* subsets and QUICK_DURATION."""
    if duration is None and quick:
        duration = QUICK_DURATION
    specs = []
    for case in cases:
        scenario = load_scenario(CASE_SCENARIOS[case])
        controllers = QUICK_CONTROLLERS[case] if quick else tuple(controller_key(c) for c in scenario.controllers)
        speeds = (QUICK_SPEEDS.get(case) if quick else None) or scenario.speed_sweep or (None,)
        specs += [RunSpec(case, scenario.name, c, v, duration) for v in speeds for c in controllers]
    return specs


def execute(spec: RunSpec, settings: RunSettings, out_root: Path, progress: bool | None = False,
            plots: bool = True) -> RunOutcome:
    """Run one spec and write its directory (worker of the process pool); plots: its run figures."""
    scenario = load_scenario(spec.scenario, speed=spec.speed)
    try:
        result = run_and_write(scenario, spec.controller, settings, out_root / f"case{spec.case}" / spec.name,
                               spec.duration, progress, plots)
    except ImportError as exc:
        return RunOutcome(spec, "skipped", f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # noqa: BLE001 - one broken run must not lose the others
        last = traceback.extract_tb(exc.__traceback__)[-1]
        return RunOutcome(spec, "failed", f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})")
    metrics = dict(result.metrics)
    return RunOutcome(spec, "ok", "", result, metrics)


def _change_pct(value: float, base: float) -> float:
    return 100.0 * (value - base) / base if base > 0 else math.nan


def add_derived(outcomes: list[RunOutcome]) -> None:
    """Reductions vs LTVMPC, smoothness change vs T-LTVMPC and step-time ratio to NMPC, per case."""
    ok = [o for o in outcomes if o.status == "ok"]
    for case in {o.spec.case for o in ok} - {1}:  # case 1 compares speeds, not controllers
        by_ctrl = {o.spec.controller: o.metrics for o in ok if o.spec.case == case}
        for o in (o for o in ok if o.spec.case == case):
            m, c = o.metrics, o.spec.controller
            base = by_ctrl.get("ltvmpc")
            if base is not None and c != "ltvmpc":
                m["lateral_median_change_vs_ltvmpc_pct"] = _change_pct(m["lateral_error_median_m"],
                                                                       base["lateral_error_median_m"])
                m["heading_median_change_vs_ltvmpc_pct"] = _change_pct(m["heading_error_median_deg"],
                                                                       base["heading_error_median_deg"])
            if "t-ltvmpc" in by_ctrl and c == "ft-ltvmpc":
                m["smoothness_change_vs_t_ltvmpc_pct"] = _change_pct(
                    m["input_smoothness_sigma_avg"], by_ctrl["t-ltvmpc"]["input_smoothness_sigma_avg"])
            if "nmpc" in by_ctrl:
                m["step_time_ratio_to_nmpc"] = m["step_time_median_ms"] / by_ctrl["nmpc"]["step_time_median_ms"]


def claims_for(spec: RunSpec) -> list[Claim]:
    return [c for c in PAPER_CLAIMS if c.case == spec.case and c.controller == spec.controller
            and (c.speed is None or spec.speed == c.speed)]


def verdict(claim: Claim, ours) -> str:
    """'met' / 'not met' for a bound, 'ours/paper = x' for a reported value, '' when ours is missing."""
    if ours is None or not math.isfinite(ours):
        return "n/a"
    if claim.relation == "<=":
        return "met" if ours <= claim.value else "not met"
    if claim.relation == "<":
        return "met" if ours < claim.value else "not met"
    return f"ours/paper = {ours / claim.value:.2f}"


def _fmt(value, spec: str = ".4g") -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float) and not math.isfinite(value):
        return "nan"
    return format(value, spec)


def write_results_csv(path: Path, outcomes: list[RunOutcome]) -> None:
    """One row per run: identity, status, metrics, derived figures, then paper_<key> per claimed key."""
    paper_keys = sorted({c.key for c in PAPER_CLAIMS})
    header = ["case", "run", "controller", "speed_mps", "status", "reason", *METRIC_COLUMNS,
              *DERIVED_COLUMNS, *(f"paper_{k}" for k in paper_keys)]
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for o in outcomes:
            m = o.metrics or {}
            paper = {c.key: c.text for c in claims_for(o.spec)}
            writer.writerow([o.spec.case, o.spec.name, o.spec.controller,
                             "" if o.spec.speed is None else o.spec.speed, o.status, o.reason,
                             *(_fmt(m.get(k), ".6g") for k in METRIC_COLUMNS),
                             *(_fmt(m.get(k), ".6g") for k in DERIVED_COLUMNS),
                             *(paper.get(k, "") for k in paper_keys)])


def _table_cell(m: dict, key, spec: str) -> str:
    if isinstance(key, tuple):
        return " / ".join(_fmt(m.get(k), spec) for k in key)
    return _fmt(m.get(key), spec)


def comparison_rows(outcomes: list[RunOutcome]) -> list[tuple]:
    """(case, run, quantity, paper, ours, verdict) for every claim whose run was planned."""
    rows = []
    for o in outcomes:
        for claim in claims_for(o.spec):
            ours = (o.metrics or {}).get(claim.key)
            missing = "(baseline run missing)" if o.status == "ok" else f"({o.status})"
            rows.append((o.spec.case, o.spec.name, claim.key, claim.text,
                         missing if ours is None else _fmt(ours), verdict(claim, ours)))
    return rows


def _ranking(outcomes, case: int, key: str) -> str:
    ok = sorted((o for o in outcomes if o.status == "ok" and o.spec.case == case), key=lambda o: o.metrics[key])
    return " < ".join(f"{o.spec.label} ({o.metrics[key]:.3g})" for o in ok)


def write_results_md(path: Path, outcomes: list[RunOutcome], header: dict, figures: dict) -> None:
    lines = ["# Closed-loop cases (paper Sec. 5)", ""]
    lines += [f"- {k}: {v}" for k, v in header.items()]
    if header.get("quick"):
        lines += ["- **quick run**: shortened durations and a subset of runs; the figures below are not "
                  "comparable with the paper's"]
    for case in sorted({o.spec.case for o in outcomes}):
        lines += ["", f"## Case {case} ({CASE_SCENARIOS[case]})", "",
                  "| run | status | " + " | ".join(c[0] for c in TABLE_COLUMNS) + " |",
                  "|---|---|" + "---|" * len(TABLE_COLUMNS)]
        for o in (o for o in outcomes if o.spec.case == case):
            cells = [_table_cell(o.metrics, key, spec) for _, key, spec in TABLE_COLUMNS] if o.metrics \
                else [""] * len(TABLE_COLUMNS)
            status = o.status if o.status == "ok" else f"{o.status}: {o.reason}"
            lines.append(f"| {o.spec.name} | {status} | " + " | ".join(cells) + " |")
        derived = [(o, k) for o in outcomes if o.spec.case == case and o.metrics
                   for k in DERIVED_COLUMNS if k in o.metrics]
        if derived:
            lines += ["", "Derived from the same runs:", ""]
            lines += [f"- {o.spec.name}: {k} = {_fmt(o.metrics[k])}" for o, k in derived]
        if case == 2:
            lines += ["", PAPER_ORDER_NOTE,
                      f"Ours, lateral error median: {_ranking(outcomes, 2, 'lateral_error_median_m')}.",
                      f"Ours, heading error max: {_ranking(outcomes, 2, 'heading_error_max_deg')}."]
        if figures.get(case):
            lines += ["", "Figures: " + ", ".join(f"[{p.name}](case{case}/{p.name})" for p in figures[case])]
    rows = comparison_rows(outcomes)
    lines += ["", "## Paper vs ours", "",
              "Bounds ('<=', '<') are checked; for reported values ('~') the ratio is given. "
              "Changes are 100 (ours - baseline) / baseline from the same invocation.", "",
              "| case | run | quantity | paper | ours | verdict |", "|---|---|---|---|---|---|"]
    lines += [f"| {' | '.join(str(c) for c in row)} |" for row in rows]
    lines += ["", "## Notes", "",
              "- The plant is awoisv_ros.sim.TruthPlant (magic-formula tires, load transfer, actuator lag, "
              "parameter error, measurement noise), not TruckSim/HIL; the path geometry is ours "
              "(config/scenarios, docs/scenarios.md).",
              "- solve_time is the QP/NLP solver call; step_time the whole controller step (linearise, "
              "discretise, update, solve, filter, wheel angles), on a shared machine (load above).",
              "- The paper's 'solving time' is not defined precisely; both are compared with its bounds.", ""]
    path.write_text("\n".join(lines))


def make_figures(case: int, outcomes: list[RunOutcome], out_dir: Path) -> list[Path]:
    """Comparison figures of one case from its successful runs."""
    from . import plots  # matplotlib only where figures are drawn

    ok = [o for o in outcomes if o.spec.case == case and o.status == "ok"]
    if not ok:
        return []
    results = {o.spec.label: o.result for o in ok}
    path = load_scenario(CASE_SCENARIOS[case]).path
    x = CASE_AXIS[case]
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    if case in (1, 3):
        files.append(plots.plot_reference(path, out_dir / "reference_path.png", CASE_SCENARIOS[case]))
    if case == 3:
        files.append(plots.plot_paths(results, path, out_dir / "paths.png"))
    if case in (1, 2):
        files.append(plots.plot_heading_tracking(results, out_dir / "heading_tracking.png", x))
    files.append(plots.plot_error_curves(results, out_dir / "errors.png", x))
    if case == 1:
        files.append(plots.plot_beta_r(results, out_dir / "beta_r.png", x))
    if case == 2:
        files.append(plots.plot_solver_boxes(results, out_dir / "solve_times.png", iterations=False))
    if case == 3:
        files.append(plots.plot_error_boxes(results, out_dir / "error_boxes.png"))
        files.append(plots.plot_yaw_rate(results, out_dir / "yaw_rate.png", x))
        files.append(plots.plot_inputs(results, out_dir / "inputs.png", x))
        files.append(plots.plot_wheel_angles(results, out_dir / "wheel_angles.png", x))
        files.append(plots.plot_solver_boxes(results, out_dir / "solver.png", iterations=True))
    return files


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="awoisv-cases", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--quick", action="store_true",
                   help=f"subset of runs, {QUICK_DURATION:g} s each (for tests and smoke checks)")
    p.add_argument("--cases", type=int, nargs="+", choices=sorted(CASE_SCENARIOS), default=sorted(CASE_SCENARIOS),
                   help="cases to run (default: 1 2 3)")
    p.add_argument("--jobs", type=int, default=1, help="parallel worker processes (default 1)")
    p.add_argument("--duration", type=positive_float, default=None,
                   help="advanced: cut every run after this many seconds")
    add_settings_arguments(p)
    p.add_argument("--no-plots", action="store_true", help="tables only: no run or comparison figures")
    p.add_argument("--quiet", action="store_true", help="no progress bars (shown on stderr, only on a terminal)")
    return p


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs: must be >= 1, got {args.jobs}")
    settings = settings_from_args(args)
    try:
        _, mpc, _ = settings.load()
        specs = plan_runs(sorted(set(args.cases)), args.quick, args.duration)
    except ValueError as exc:
        parser.error(str(exc))
    check_duration(parser, args.duration, mpc)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    started, machine = time.perf_counter(), machine_info()
    outcomes = []
    with tqdm(total=len(specs), desc="cases", unit="run", disable=True if args.quiet else None) as bar:
        if args.jobs == 1:
            for spec in specs:
                bar.set_postfix_str(f"case{spec.case}/{spec.name}")
                outcomes.append(execute(spec, settings, out, progress=False if args.quiet else None,
                                        plots=not args.no_plots))
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=args.jobs) as pool:
                futures = [pool.submit(execute, spec, settings, out, False, not args.no_plots) for spec in specs]
                for future in as_completed(futures):
                    outcomes.append(future.result())
                    bar.update(1)
    order = {spec: i for i, spec in enumerate(specs)}
    outcomes.sort(key=lambda o: order[o.spec])
    add_derived(outcomes)
    figures = {} if args.no_plots else {case: make_figures(case, outcomes, out / f"case{case}")
                                        for case in sorted(set(args.cases))}
    duration = specs[0].duration if specs and specs[0].duration else "none (scenario stop rule)"
    header = {"quick": args.quick, "runs": len(specs), "duration override (s)": duration, "jobs": args.jobs,
              "noise": settings.noise, "seed": "plant file" if settings.seed is None else settings.seed,
              "cpu count": machine["cpu_count"], "python": machine["python"],
              "load average at start": machine["load_average"],
              "load average at end": tuple(round(x, 2) for x in os.getloadavg()),
              "wall time (s)": round(time.perf_counter() - started, 1)}
    write_results_csv(out / "results.csv", outcomes)
    write_results_md(out / "results.md", outcomes, header, figures)
    for o in (o for o in outcomes if o.status != "ok"):
        print(f"case{o.spec.case}/{o.spec.name}: {o.status}: {o.reason}")
    if not args.quiet:
        n_ok = sum(o.status == "ok" for o in outcomes)
        print(f"{n_ok}/{len(outcomes)} runs ok; results in {out / 'results.md'}")
    return 1 if any(o.status == "failed" for o in outcomes) else 0


if __name__ == "__main__":
    raise SystemExit(main())
