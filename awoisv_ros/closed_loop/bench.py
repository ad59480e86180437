"""`awoisv-bench`: controller timing on replayed closed-loop inputs (a command, not a test).

One closed-loop run (default: case2 at 5 m/s with LTVMPC) records every (MeasuredState, reference
horizon) pair its controller receives. The benchmarked controllers, freshly built, then step through
the same recorded pairs interleaved (each takes the next --block pairs in turn, rotating order), so
every ratio compares steps timed under the same machine state; the first --warmup steps are
dropped. Per controller: Command.step_time_s (linearise + discretise + QP update + solve + filter +
wheel angles), the wall time of the step call, Command.solve_time_s and iterations (median / p99 /
max), and the ratio of the median step time to NMPC's. This is repeated --repeats times (fresh
controllers each time) in one invocation: every figure is the median over the runs, printed with
its spread (min-max). The controllers' internal state (warm start, tube, filter) evolves on the
replayed states, which changes nothing for timing. Writes DIR/controller_bench.json.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..control import CONTROLLER_NAMES, make_controller
from ..frenet import load_scenario
from ..metrics import SMOOTHNESS_WINDOW
from . import runner
from .cli import add_settings_arguments, positive_float, settings_from_args

RESULT_FILE = "controller_bench.json"
DEFAULT_STEPS = 800
DEFAULT_WARMUP = 20
TARGET_CONTROLLER = "ft-ltvmpc"
TARGETS = {"step_time_median_ms": 0.5, "step_time_p99_ms": 1.0, "speedup_vs_nmpc": 25.0}  # issue 12
DEFAULT_REPEATS = 3
_LIBRARIES = ("numpy", "scipy", "osqp", "casadi", "numba", "ros-jazzy-rclpy")


def machine_info() -> dict:
    """CPU count, Python, platform, library versions and the current load average."""
    from importlib import metadata  # slow to import: only where used (CLI start-up)

    versions = {}
    for lib in _LIBRARIES:
        try:
            versions[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            versions[lib] = None
    return {"cpu_count": os.cpu_count(), "python": platform.python_version(),
            "implementation": platform.python_implementation(), "platform": platform.platform(),
            "libraries": versions, "load_average": [round(x, 2) for x in os.getloadavg()]}


def libraries_text(machine: dict) -> str:
    """The library versions of machine_info(), as printed beside timing figures."""
    return ", ".join(f"{lib} {ver or 'not installed'}" for lib, ver in machine["libraries"].items())


def python_speed_text(speed_ms) -> str:
    """The gauge at start and end of a benchmark, as printed."""
    return f"python speed sum(range(10**6)) {speed_ms[0]:.1f} -> {speed_ms[1]:.1f} ms"


def python_speed_ms() -> float:
    """The interpreter's speed on this machine now: best of 5 timings of sum(range(10**6)), in ms
    (as `python -m timeit`). A gauge printed beside timing figures: on the project's 2-core VM it
    read 9.4 ms in a fast state and 25 ms in a slow one, and every timing followed it."""
    import timeit

    return min(timeit.repeat("sum(range(10**6))", number=10, repeat=5)) / 10 * 1e3


class _RecordingController:
    """Passes steps through to a controller and keeps each (measured, reference) pair."""

    def __init__(self, controller):
        self._controller = controller
        self.pairs = []

    def step(self, measured, reference):
        self.pairs.append((measured, reference))
        return self._controller.step(measured, reference)


def record_inputs(scenario, controller: str, steps: int, vehicle, mpc, plant, progress: bool = False) -> list:
    """The first `steps` controller inputs of a closed-loop run (ValueError if the run is shorter).

    runner.simulate builds its controller by name, so the factory it uses is wrapped for this call.
    """
    from unittest import mock

    recorders = []

    def factory(name, veh, config=None):
        recorders.append(_RecordingController(make_controller(name, veh, config)))
        return recorders[-1]

    with mock.patch.object(runner, "make_controller", factory):
        runner.simulate(scenario, controller, vehicle=vehicle, mpc_config=mpc, plant_config=plant,
                        duration=steps * mpc.control_period, progress=progress)
    pairs = recorders[0].pairs[:steps]
    if len(pairs) < steps:
        raise ValueError(f"steps: the {scenario.name} run ended after {len(pairs)} control steps, "
                         f"{steps} requested")
    return pairs


def _stats(values_s) -> dict:
    ms = np.asarray(values_s, dtype=float) * 1e3
    return {"median": float(np.median(ms)), "p99": float(np.percentile(ms, 99)), "max": float(ms.max())}


def _entry(step, wall, solve, iters, statuses) -> dict:
    iterations = np.asarray(iters, dtype=float)
    return {"status": "ok", "samples": len(step),
            "step_time_ms": _stats(step), "wall_time_ms": _stats(wall), "solve_time_ms": _stats(solve),
            "iterations": {"median": float(np.median(iterations)), "max": int(iterations.max())},
            "solver_failures": int(sum(s not in ("solved", "solved_inaccurate") for s in statuses))}


def time_controllers(names, pairs: list, warmup: int, vehicle, mpc, block: int = 1,
                     progress: bool = False) -> dict:
    """Replay `pairs` into one fresh controller per name, interleaved: each controller takes the
    next `block` pairs in turn (the order rotating every round), so all of them are timed under the
    same machine state. Timing statistics of the steps after `warmup`, per name; an ImportError
    while building one (e.g. NMPC's module absent) gives it status 'skipped'."""
    results, controllers = {}, {}
    for name in names:
        try:
            controllers[name] = make_controller(name, vehicle, mpc)
        except ImportError as exc:
            results[name] = {"status": "skipped", "reason": f"{type(exc).__name__}: {exc}"}
    samples = {name: ([], [], [], [], []) for name in controllers}
    order = list(controllers)
    rounds = range(0, len(pairs), block)
    for round_index, first in enumerate(tqdm(rounds, desc="interleaved", disable=not progress, leave=False)):
        shift = round_index % max(len(order), 1)
        for name in order[shift:] + order[:shift]:
            controller, (step, wall, solve, iters, statuses) = controllers[name], samples[name]
            for measured, reference in pairs[first:first + block]:
                t0 = time.perf_counter()
                cmd = controller.step(measured, reference)
                wall.append(time.perf_counter() - t0)
                step.append(cmd.step_time_s)
                solve.append(cmd.solve_time_s)
                iters.append(cmd.iterations)
                statuses.append(cmd.status.value)
    for name in names:
        if name in samples:
            results[name] = _entry(*(series[warmup:] for series in samples[name]))
    return results


def time_controller(name: str, pairs: list, warmup: int, vehicle, mpc, progress: bool = False) -> dict:
    """One controller alone (time_controllers with a single name)."""
    return time_controllers([name], pairs, warmup, vehicle, mpc, progress=progress)[name]


def add_nmpc_ratios(results: dict) -> None:
    """step_median_ratio_to_nmpc and speedup_vs_nmpc for every timed controller (None without NMPC)."""
    nmpc = results.get("nmpc", {})
    ref = nmpc["step_time_ms"]["median"] if nmpc.get("status") == "ok" else None
    for entry in results.values():
        if entry["status"] != "ok":
            continue
        median = entry["step_time_ms"]["median"]
        entry["step_median_ratio_to_nmpc"] = median / ref if ref else None
        entry["speedup_vs_nmpc"] = ref / median if ref and median > 0 else None


def _target_values(entry: dict) -> dict:
    ok = entry.get("status") == "ok"
    return {"step_time_median_ms": entry["step_time_ms"]["median"] if ok else None,
            "step_time_p99_ms": entry["step_time_ms"]["p99"] if ok else None,
            "speedup_vs_nmpc": entry.get("speedup_vs_nmpc") if ok else None}


def _meets(key: str, value) -> bool | None:
    if value is None:
        return None
    return value >= TARGETS[key] if key.startswith("speedup") else value <= TARGETS[key]


def check_targets(results: dict, runs: list | None = None) -> dict:
    """TARGETS for TARGET_CONTROLLER: {name: {target, value, met}} (value/met None when not
    measured). With `runs` (the per-run results), also runs_met: in how many runs it was met."""
    values = _target_values(results.get(TARGET_CONTROLLER, {}))
    per_run = [_target_values(run.get(TARGET_CONTROLLER, {})) for run in runs or []]
    out = {}
    for key, bound in TARGETS.items():
        relation = ">=" if key.startswith("speedup") else "<="
        out[key] = {"target": f"{relation} {bound:g}", "value": values[key], "met": _meets(key, values[key])}
        if runs:
            out[key]["runs_met"] = sum(bool(_meets(key, v[key])) for v in per_run)
            out[key]["runs"] = len(per_run)
    return out


_SUMMARY = {"step_time_ms": ("median", "p99", "max"), "wall_time_ms": ("median", "p99", "max"),
            "solve_time_ms": ("median", "p99", "max")}


def summarize_runs(runs: list) -> dict:
    """Per controller, every figure as the median over the runs, with the runs' values in
    `spread` (min, max) and `per_run`; the NMPC ratios are those of each run (same machine state)."""
    summary = {}
    for name, first in runs[0].items():
        entries = [run[name] for run in runs]
        if first["status"] != "ok":
            summary[name] = first
            continue
        out = {"status": "ok", "runs": len(entries), "samples": first["samples"]}
        per_run, spread = {}, {}
        for group, stats in _SUMMARY.items():
            out[group] = {}
            for stat in stats:
                values = [e[group][stat] for e in entries]
                out[group][stat] = float(np.median(values))
                per_run[f"{group}.{stat}"] = values
                spread[f"{group}.{stat}"] = [min(values), max(values)]
        out["iterations"] = {"median": float(np.median([e["iterations"]["median"] for e in entries])),
                             "max": max(e["iterations"]["max"] for e in entries)}
        out["solver_failures"] = sum(e["solver_failures"] for e in entries)
        for key in ("step_median_ratio_to_nmpc", "speedup_vs_nmpc"):
            values = [e.get(key) for e in entries]
            if None in values:
                out[key] = None
            else:
                out[key] = float(np.median(values))
                per_run[key] = values
                spread[key] = [min(values), max(values)]
        out["per_run"], out["spread"] = per_run, spread
        summary[name] = out
    return summary


def format_table(results: dict, targets: dict) -> str:
    """Plain-text table of the results (medians over the runs, with the spread of the step median
    and of the ratio when there were several runs), with the FT-LTVMPC targets below it."""
    head = (f"{'controller':<10} {'step med':>9} {'p99':>8} {'max':>8} {'solve med':>9} {'p99':>8} "
            f"{'max':>8} {'it med':>6} {'it max':>6} {'fail':>4} {'/NMPC':>7} {'x faster':>8}  spread over runs")
    lines = ["times in ms", head, "-" * len(head)]
    for name, e in results.items():
        if e["status"] != "ok":
            lines.append(f"{name:<10} {e['status']}: {e['reason']}")
            continue
        st, so = e["step_time_ms"], e["solve_time_ms"]
        ratio, speedup = e.get("step_median_ratio_to_nmpc"), e.get("speedup_vs_nmpc")
        spread = e.get("spread", {})
        notes = []
        if "step_time_ms.median" in spread:
            lo, hi = spread["step_time_ms.median"]
            notes.append(f"step med {lo:.3f}-{hi:.3f}")
        if "step_time_ms.p99" in spread:
            lo, hi = spread["step_time_ms.p99"]
            notes.append(f"p99 {lo:.3f}-{hi:.3f}")
        if "speedup_vs_nmpc" in spread:
            lo, hi = spread["speedup_vs_nmpc"]
            notes.append(f"x faster {lo:.1f}-{hi:.1f}")
        lines.append(f"{name:<10} {st['median']:9.3f} {st['p99']:8.3f} {st['max']:8.3f} {so['median']:9.3f} "
                     f"{so['p99']:8.3f} {so['max']:8.3f} {e['iterations']['median']:6g} "
                     f"{e['iterations']['max']:6d} {e['solver_failures']:4d} "
                     f"{'n/a' if ratio is None else f'{ratio:.3f}':>7} "
                     f"{'n/a' if speedup is None else f'{speedup:.1f}':>8}  {', '.join(notes)}")
    lines.append(f"targets for {TARGET_CONTROLLER} (median over the runs):")
    for key, t in targets.items():
        value = "not measured" if t["value"] is None else f"{t['value']:.3f}"
        verdict = "n/a" if t["met"] is None else ("met" if t["met"] else "NOT met")
        runs = f", met in {t['runs_met']}/{t['runs']} runs" if "runs" in t and t["met"] is not None else ""
        lines.append(f"  {key} {t['target']}: {value} ({verdict}{runs})")
    return "\n".join(lines)


def run_benchmark(pairs: list, controllers, warmup: int, vehicle, mpc, repeats: int = 3, block: int = 1,
                  progress: bool = False) -> tuple[list, dict, dict]:
    """`repeats` interleaved timing runs on the same recorded pairs: (per-run results, summary, targets)."""
    runs = []
    for _ in range(repeats):
        results = time_controllers(controllers, pairs, warmup, vehicle, mpc, block, progress)
        add_nmpc_ratios(results)
        runs.append(results)
    summary = summarize_runs(runs)
    return runs, summary, check_targets(summary, runs)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="awoisv-bench", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True, help=f"output directory ({RESULT_FILE})")
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="timed steps per controller, after warm-up")
    p.add_argument("--warmup", type=int, default=DEFAULT_WARMUP, help="first steps left out of the statistics")
    p.add_argument("--repeats", type=int, default=DEFAULT_REPEATS,
                   help="timing runs on the same recording, in one invocation (figures: median over runs)")
    p.add_argument("--block", type=int, default=1,
                   help="steps each controller takes in turn (1: interleaved step by step)")
    p.add_argument("--controllers", nargs="+", choices=CONTROLLER_NAMES, default=list(CONTROLLER_NAMES),
                   help="controllers to time (default: all five)")
    p.add_argument("--scenario", default="case2", help="scenario of the recording run")
    p.add_argument("--speed", type=positive_float, default=5.0, help="peak speed of the recording run (m/s)")
    p.add_argument("--record-controller", choices=CONTROLLER_NAMES, default="ltvmpc",
                   help="controller driving the recording run")
    add_settings_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress bars, no table")
    return p


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps: must be >= 1, got {args.steps}")
    if args.repeats < 1:
        parser.error(f"--repeats: must be >= 1, got {args.repeats}")
    if args.block < 1:
        parser.error(f"--block: must be >= 1, got {args.block}")
    if args.warmup < 0:
        parser.error(f"--warmup: must be >= 0, got {args.warmup}")
    if args.steps + args.warmup < SMOOTHNESS_WINDOW:
        parser.error(f"--steps + --warmup: must be >= {SMOOTHNESS_WINDOW} (the recording run's metrics need "
                     f"that many samples), got {args.steps + args.warmup}")
    started, machine = time.perf_counter(), machine_info()
    speed_start = python_speed_ms()
    settings = settings_from_args(args)
    try:
        vehicle, mpc, plant = settings.load()
        scenario = load_scenario(args.scenario, speed=args.speed)
    except ValueError as exc:
        parser.error(str(exc))
    total = args.steps + args.warmup
    try:
        pairs = record_inputs(scenario, args.record_controller, total, vehicle, mpc, plant, progress=not args.quiet)
    except ValueError as exc:
        parser.error(str(exc))
    controllers = list(dict.fromkeys(args.controllers))
    runs, results, targets = run_benchmark(pairs, controllers, args.warmup, vehicle, mpc, args.repeats,
                                           args.block, progress=not args.quiet)
    report = {
        "machine": machine,
        "recording": {"scenario": scenario.name, "speed_mps": scenario.speed, "controller": args.record_controller,
                      "steps_recorded": total, "warmup_dropped": args.warmup, "timed_steps": args.steps,
                      "sim_time_s": total * mpc.control_period, "measurement_noise": settings.noise},
        "timing": {"repeats": args.repeats, "block": args.block, "interleaved": len(controllers) > 1},
        "controllers": results,
        "runs": runs,
        "targets": {TARGET_CONTROLLER: targets},
        "load_average_end": [round(x, 2) for x in os.getloadavg()],
        "python_speed_ms": [round(speed_start, 2), round(python_speed_ms(), 2)],
        "runtime_s": time.perf_counter() - started,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / RESULT_FILE).write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
    if not args.quiet:
        print(format_table(results, targets))
        print(f"machine: {machine['cpu_count']} CPUs, Python {machine['python']}, load average at start "
              f"{machine['load_average']}, {python_speed_text(report['python_speed_ms'])} -> {args.out / RESULT_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
