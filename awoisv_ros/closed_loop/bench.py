"""`awoisv-bench`: controller timing on replayed closed-loop inputs (a command, not a test).

One closed-loop run (default: case2 at 5 m/s with LTVMPC) records every (MeasuredState, reference
horizon) pair its controller receives. Each benchmarked controller, freshly built, then steps through
the same recorded pairs; the first --warmup steps are dropped. Per controller: Command.step_time_s
(linearise + discretise + QP update + solve + filter + wheel angles), the wall time of the step call,
Command.solve_time_s and iterations (median / p99 / max), and the ratio of the median step time to
NMPC's from the same invocation. The controllers' internal state (warm start, tube, filter) evolves
on the replayed states, which changes nothing for timing. Writes DIR/controller_bench.json.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import time
from importlib import metadata
from pathlib import Path
from unittest import mock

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
TARGETS = {"step_time_median_ms": 1.0, "step_time_p99_ms": 2.5, "speedup_vs_nmpc": 20.0}
_LIBRARIES = ("numpy", "scipy", "osqp", "casadi")


def machine_info() -> dict:
    """CPU count, Python, platform, library versions and the current load average."""
    versions = {}
    for lib in _LIBRARIES:
        try:
            versions[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            versions[lib] = None
    return {"cpu_count": os.cpu_count(), "python": platform.python_version(),
            "implementation": platform.python_implementation(), "platform": platform.platform(),
            "libraries": versions, "load_average": [round(x, 2) for x in os.getloadavg()]}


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


def time_controller(name: str, pairs: list, warmup: int, vehicle, mpc, progress: bool = False) -> dict:
    """Replay `pairs` into a fresh controller; timing statistics of the steps after `warmup`.
    An ImportError while building it (e.g. NMPC's module absent) gives status 'skipped'."""
    try:
        controller = make_controller(name, vehicle, mpc)
    except ImportError as exc:
        return {"status": "skipped", "reason": f"{type(exc).__name__}: {exc}"}
    step, wall, solve, iters, statuses = [], [], [], [], []
    for measured, reference in tqdm(pairs, desc=name, disable=not progress, leave=False):
        t0 = time.perf_counter()
        cmd = controller.step(measured, reference)
        wall.append(time.perf_counter() - t0)
        step.append(cmd.step_time_s)
        solve.append(cmd.solve_time_s)
        iters.append(cmd.iterations)
        statuses.append(cmd.status.value)
    kept = slice(warmup, None)
    iterations = np.asarray(iters[kept], dtype=float)
    return {"status": "ok", "samples": len(step[kept]),
            "step_time_ms": _stats(step[kept]), "wall_time_ms": _stats(wall[kept]),
            "solve_time_ms": _stats(solve[kept]),
            "iterations": {"median": float(np.median(iterations)), "max": int(iterations.max())},
            "solver_failures": int(sum(s not in ("solved", "solved_inaccurate") for s in statuses[kept]))}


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


def check_targets(results: dict) -> dict:
    """TARGETS for TARGET_CONTROLLER: {name: {target, value, met}} (value/met None when not measured)."""
    entry = results.get(TARGET_CONTROLLER, {})
    ok = entry.get("status") == "ok"
    values = {"step_time_median_ms": entry["step_time_ms"]["median"] if ok else None,
              "step_time_p99_ms": entry["step_time_ms"]["p99"] if ok else None,
              "speedup_vs_nmpc": entry.get("speedup_vs_nmpc") if ok else None}
    out = {}
    for key, bound in TARGETS.items():
        value = values[key]
        relation = ">=" if key.startswith("speedup") else "<="
        met = None if value is None else (value >= bound if relation == ">=" else value <= bound)
        out[key] = {"target": f"{relation} {bound:g}", "value": value, "met": met}
    return out


def format_table(results: dict, targets: dict) -> str:
    """Plain-text table of the results, with the FT-LTVMPC targets below it."""
    head = (f"{'controller':<10} {'step med':>9} {'p99':>8} {'max':>8} {'solve med':>9} {'p99':>8} "
            f"{'max':>8} {'it med':>6} {'it max':>6} {'fail':>4} {'/NMPC':>7}")
    lines = ["times in ms", head, "-" * len(head)]
    for name, e in results.items():
        if e["status"] != "ok":
            lines.append(f"{name:<10} {e['status']}: {e['reason']}")
            continue
        st, so = e["step_time_ms"], e["solve_time_ms"]
        ratio = e.get("step_median_ratio_to_nmpc")
        lines.append(f"{name:<10} {st['median']:9.3f} {st['p99']:8.3f} {st['max']:8.3f} {so['median']:9.3f} "
                     f"{so['p99']:8.3f} {so['max']:8.3f} {e['iterations']['median']:6g} "
                     f"{e['iterations']['max']:6d} {e['solver_failures']:4d} "
                     f"{'n/a' if ratio is None else f'{ratio:.3f}':>7}")
    lines.append(f"targets for {TARGET_CONTROLLER}:")
    for key, t in targets.items():
        value = "not measured" if t["value"] is None else f"{t['value']:.3f}"
        verdict = "n/a" if t["met"] is None else ("met" if t["met"] else "NOT met")
        lines.append(f"  {key} {t['target']}: {value} ({verdict})")
    return "\n".join(lines)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="awoisv-bench", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True, help=f"output directory ({RESULT_FILE})")
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="timed steps per controller, after warm-up")
    p.add_argument("--warmup", type=int, default=DEFAULT_WARMUP, help="first steps left out of the statistics")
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
    if args.warmup < 0:
        parser.error(f"--warmup: must be >= 0, got {args.warmup}")
    if args.steps + args.warmup < SMOOTHNESS_WINDOW:
        parser.error(f"--steps + --warmup: must be >= {SMOOTHNESS_WINDOW} (the recording run's metrics need "
                     f"that many samples), got {args.steps + args.warmup}")
    started, machine = time.perf_counter(), machine_info()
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
    results = {name: time_controller(name, pairs, args.warmup, vehicle, mpc, progress=not args.quiet)
               for name in controllers}
    add_nmpc_ratios(results)
    targets = check_targets(results)
    report = {
        "machine": machine,
        "recording": {"scenario": scenario.name, "speed_mps": scenario.speed, "controller": args.record_controller,
                      "steps_recorded": total, "warmup_dropped": args.warmup, "timed_steps": args.steps,
                      "sim_time_s": total * mpc.control_period, "measurement_noise": settings.noise},
        "controllers": results,
        "targets": {TARGET_CONTROLLER: targets},
        "load_average_end": [round(x, 2) for x in os.getloadavg()],
        "runtime_s": time.perf_counter() - started,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / RESULT_FILE).write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
    if not args.quiet:
        print(format_table(results, targets))
        print(f"machine: {machine['cpu_count']} CPUs, Python {machine['python']}, load average at start "
              f"{machine['load_average']} -> {args.out / RESULT_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
