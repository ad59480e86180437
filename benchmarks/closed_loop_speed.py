"""Offline closed-loop speed (issue 12): plant right-hand side, Case 3 real-time factor, CLI start-up
and controller step times, each printed next to its target.

    python -m benchmarks.closed_loop_speed --out DIR [--quick] [--reference] [--agreement]

1. Plant: time per call of the truth plant's right-hand side, Python reference (TruthPlant._rhs)
   against the compiled kernel (sim/fast_rhs.py, call overhead included), and of one 20 ms plant
   step (10 RK4 substeps) with each; numba's import, cold compile (empty cache directory) and
   cache-load times, each in a fresh process.
2. Closed loop: Case 3 with FT-LTVMPC against the (compiled) truth plant, whole `simulate` calls
   (controller and plant built inside), --runs times: real-time factor = simulated time / wall
   time, median over the runs (target >= 25), and the same on process CPU time (robust on a
   shared machine). --reference adds one run on the Python plant and the largest difference of
   its metrics; --agreement runs FT-LTVMPC on Cases 1-3 with both plants and prints the largest
   metric differences (slow: the reference plant runs at about 3x real time).
3. Start-up: wall time of `<cli> --help` for the installed console scripts and of importing their
   modules, each in a fresh process, median of 3 (target < 1 s).
4. Controllers: awoisv-bench's interleaved timing (closed_loop/bench.py) with its targets: FT-LTVMPC
   median <= 0.5 ms, p99 <= 1.0 ms, >= 25x faster than NMPC, ratios and spread over 3 runs.
--quick shrinks every part to a few hundred steps (the test suite runs it; no timing assertions).
Writes DIR/closed_loop_speed.json.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import awoisv_ros  # noqa: F401  (first: single-threaded BLAS before numpy loads, as every entry point)

# isort: split
import numpy as np

from awoisv_ros.closed_loop.bench import libraries_text, machine_info, python_speed_ms, python_speed_text

RESULT_FILE = "closed_loop_speed.json"
TARGETS = {"realtime_factor": 25.0, "cli_start_s": 1.0}
CLIS = {"awoisv-sim": "awoisv_ros.closed_loop.cli", "awoisv-cases": "awoisv_ros.closed_loop.cases",
        "awoisv-bench": "awoisv_ros.closed_loop.bench", "awoisv-hil": "awoisv_ros.hil.runner",
        "awoisv-report": "awoisv_ros.bag.report"}
SCENARIO, CONTROLLER = "case3", "ft-ltvmpc"
SECTIONS = ("plant", "closed_loop", "cli", "controllers")
AGREEMENT_CASES = ("case1", "case2", "case3")
METRIC_KEYS = ("lateral_error_max_m", "lateral_error_median_m", "lateral_error_rms_m", "heading_error_max_deg",
               "heading_error_median_deg", "heading_error_rms_deg", "input_smoothness_sigma_avg",
               "iterations_median", "iterations_max", "solver_failures", "duration_s")
_JIT_PROBE = """
import json, sys, time
t0 = time.perf_counter()
import numba  # noqa: F401
t1 = time.perf_counter()
import numpy as np
from awoisv_ros.sim import TruthPlant
from awoisv_ros.vehicle import VehicleParams
t2 = time.perf_counter()
plant = TruthPlant(VehicleParams.default())
plant.step(np.zeros(plant._n), np.zeros(plant._n), 0.02)
t3 = time.perf_counter()
print(json.dumps({"import_numba_s": t1 - t0, "first_plant_s": t3 - t2}))
"""


def _stats(values) -> dict:
    a = np.asarray(values, dtype=float)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "min": float(a.min()),
            "max": float(a.max()), "samples": int(a.size)}


def _per_call_us(fn, calls: int, batch: int = 20) -> dict:
    """Time per call (us) of fn(i), measured over batches of `batch` calls."""
    samples = []
    for start in range(0, calls, batch):
        count = min(batch, calls - start)
        t0 = time.perf_counter()
        for i in range(start, start + count):
            fn(i)
        samples.append((time.perf_counter() - t0) / count * 1e6)
    return _stats(samples)


def plant_timing(calls: int, seed: int = 0) -> dict:
    """Per-call times (us) of the reference and compiled RHS and of a 20 ms step with each."""
    from awoisv_ros.sim import PlantConfig, TruthPlant
    from awoisv_ros.vehicle import VehicleParams

    vehicle, config = VehicleParams.default(), PlantConfig.default()
    fast = TruthPlant(vehicle, config, rhs="numba")
    reference = TruthPlant(vehicle, config, rhs="python")
    rng = np.random.default_rng(seed)
    n = fast._n
    for plant in (fast, reference):
        plant.reset(vx=6.0, vy=0.5, r=0.2, delta=np.full(n, 0.1))
    base = fast._s.copy()
    states = base + rng.normal(0.0, 0.05, (calls, base.size)) * np.maximum(np.abs(base), 0.1)
    cmds = rng.uniform(-0.3, 0.3, (calls, n))
    torques = rng.uniform(-500.0, 500.0, (calls, n))
    fast._rhs_compiled(states[0], cmds[0], torques[0])  # kernel loaded before timing
    out = {"rhs_reference_us": _per_call_us(lambda i: reference._rhs(states[i], cmds[i], torques[i]), calls),
           "rhs_compiled_us": _per_call_us(lambda i: fast._rhs_compiled(states[i], cmds[i], torques[i]), calls)}
    steps = max(calls // 10, 10)
    for name, plant in (("step_reference_us", reference), ("step_compiled_us", fast)):
        plant.reset(vx=6.0, vy=0.5, r=0.2, delta=np.full(n, 0.1))
        out[name] = _per_call_us(lambda i: plant.step(cmds[i % calls], torques[i % calls], 0.02), steps, batch=5)
    out["rhs_speedup"] = out["rhs_reference_us"]["median"] / out["rhs_compiled_us"]["median"]
    out["step_speedup"] = out["step_reference_us"]["median"] / out["step_compiled_us"]["median"]
    return out


def jit_timing(cold: bool) -> dict:
    """numba import and first-plant times in fresh processes: with the package's cache (as users
    run it) and, if `cold`, in an empty cache directory (compile) then again there (cache load)."""
    def probe(env):
        done = subprocess.run([sys.executable, "-c", _JIT_PROBE], env=env, capture_output=True, text=True,
                              timeout=1800, check=True)
        return json.loads(done.stdout.strip().splitlines()[-1])

    out = {"default_cache": probe(dict(os.environ))}
    if cold:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            out["cold_compile"] = probe(env)
            out["cache_load"] = probe(env)
    return out


def closed_loop_runs(runs: int, duration: float | None, plant_rhs: str = "numba") -> list[dict]:
    """`runs` whole simulate() calls of Case 3 / FT-LTVMPC: wall and CPU time, real-time factors."""
    from awoisv_ros.closed_loop.cli import RunSettings
    from awoisv_ros.closed_loop.runner import simulate
    from awoisv_ros.frenet import load_scenario

    scenario = load_scenario(SCENARIO)
    vehicle, mpc, plant = RunSettings().load()  # parsed once, as awoisv-sim and awoisv-cases do
    configs = dict(vehicle=vehicle, mpc_config=mpc, plant_config=plant, progress=False, plant_rhs=plant_rhs)
    simulate(scenario, CONTROLLER, duration=0.5, **configs)  # imports and kernel load, not timed
    out = []
    for _ in range(runs):
        wall, cpu = time.perf_counter(), time.process_time()
        result = simulate(scenario, CONTROLLER, duration=duration, **configs)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        sim_time = len(result.statuses) * 0.02
        out.append({"plant_rhs": plant_rhs, "sim_time_s": sim_time, "steps": len(result.statuses),
                    "wall_s": wall, "cpu_s": cpu, "realtime_factor": sim_time / wall,
                    "realtime_factor_cpu": sim_time / cpu, "metrics": _metric_subset(result.metrics)})
    return out


def _metric_subset(metrics: dict) -> dict:
    return {k: float(metrics[k]) for k in METRIC_KEYS}


def metric_differences(a: dict, b: dict) -> dict:
    """|a - b| per metric, and the largest relative difference (to max(|b|, 1e-12))."""
    diffs = {k: abs(a[k] - b[k]) for k in METRIC_KEYS}
    rel = max(d / max(abs(b[k]), 1e-12) for k, d in diffs.items())
    return {"absolute": diffs, "largest_relative": rel}


def agreement(cases=AGREEMENT_CASES) -> dict:
    """FT-LTVMPC metrics of each case (scenario defaults) with the compiled and the reference plant."""
    from awoisv_ros.closed_loop.runner import simulate
    from awoisv_ros.frenet import load_scenario

    out = {}
    for name in cases:
        scenario = load_scenario(name)
        fast = simulate(scenario, CONTROLLER, progress=False)
        reference = simulate(scenario, CONTROLLER, progress=False, plant_rhs="python")
        states = max(float(np.max(np.abs(fast.series[k] - reference.series[k]))) for k in ("x", "y", "psi", "v"))
        out[name] = {**metric_differences(_metric_subset(fast.metrics), _metric_subset(reference.metrics)),
                     "largest_state_difference": states,
                     "same_iterations": bool(np.array_equal(fast.series["iterations"], reference.series["iterations"]))}
    return out


def cli_start(names, repeats: int) -> dict:
    """Median wall time (s) of `<cli> --help` and of importing its module, fresh processes."""
    bin_dir = Path(sys.executable).parent
    out = {}
    for name in names:
        exe = bin_dir / name
        entry = {}
        if exe.exists():
            entry["help_s"] = _median_run([str(exe), "--help"], repeats)
        else:
            entry["help_s"] = None
            entry["note"] = f"{exe} not installed"
        entry["import_s"] = _median_run([sys.executable, "-c", f"import {CLIS[name]}"], repeats)
        out[name] = entry
    return out


def _median_run(cmd, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True, timeout=600)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def controller_timing(steps: int, warmup: int, repeats: int, controllers) -> dict:
    """closed_loop/bench.py on its default recording: per-run results, summary, targets."""
    from awoisv_ros.closed_loop import bench
    from awoisv_ros.closed_loop.cli import RunSettings
    from awoisv_ros.frenet import load_scenario

    vehicle, mpc, plant = RunSettings().load()
    pairs = bench.record_inputs(load_scenario("case2", speed=5.0), "ltvmpc", steps + warmup, vehicle, mpc, plant)
    runs, summary, targets = bench.run_benchmark(pairs, controllers, warmup, vehicle, mpc, repeats)
    return {"steps": steps, "warmup": warmup, "repeats": repeats, "controllers": summary, "runs": runs,
            "targets": targets, "table": bench.format_table(summary, targets)}


def _verdict(ok) -> str:
    return "n/a" if ok is None else ("met" if ok else "NOT met")


def report_lines(report: dict) -> list[str]:
    """The printed summary: every figure next to its target."""
    lines = [f"closed-loop speed benchmark, {report['started']} (load average at start "
             f"{report['load_average_start']}, at end {report['load_average_end']}, {os.cpu_count()} CPUs; "
             f"{python_speed_text(report['python_speed_ms'])})"]
    if "machine" in report:
        lines.append(f"  Python {report['machine']['python']}; {libraries_text(report['machine'])}")
    if "plant" in report:
        lines += _plant_lines(report)
    if "closed_loop" in report:
        lines += _closed_loop_lines(report)
    for name, a in report.get("agreement", {}).items():
        lines.append(f"agreement {name} ({CONTROLLER}, compiled vs reference plant): largest relative metric "
                     f"difference {a['largest_relative']:.2e}, largest x/y/psi/v difference "
                     f"{a['largest_state_difference']:.2e}, same OSQP iterations: {a['same_iterations']}")
    if "cli" in report:
        lines += _cli_lines(report)
    if "controllers" in report:
        c = report["controllers"]
        lines += [f"controllers ({c['steps']} timed steps, interleaved step by step, {c['repeats']} run(s)):",
                  *("  " + line for line in c["table"].splitlines())]
    return lines


def _plant_lines(report: dict) -> list[str]:
    p = report["plant"]
    lines = ["plant right-hand side (per call, median over batches):",
              f"  reference (Python) {p['rhs_reference_us']['median']:9.1f} us   compiled (numba) "
              f"{p['rhs_compiled_us']['median']:7.2f} us   ({p['rhs_speedup']:.0f}x)",
              f"  20 ms plant step   {p['step_reference_us']['median']:9.1f} us   compiled         "
              f"{p['step_compiled_us']['median']:7.2f} us   ({p['step_speedup']:.0f}x)"]
    jit = report["jit"]
    d = jit["default_cache"]
    lines.append(f"  numba import {d['import_numba_s']:.2f} s; first plant (kernel from the package cache) "
                 f"{d['first_plant_s']:.2f} s")
    if "cold_compile" in jit:
        lines.append(f"  empty cache: compile {jit['cold_compile']['first_plant_s']:.1f} s, then cache load "
                     f"{jit['cache_load']['first_plant_s']:.2f} s")
    return lines


def _closed_loop_lines(report: dict) -> list[str]:
    cl = report["closed_loop"]
    rtf = [r["realtime_factor"] for r in cl["runs"]]
    rtf_cpu = [r["realtime_factor_cpu"] for r in cl["runs"]]
    lines = [f"closed loop {SCENARIO} / {CONTROLLER} ({cl['runs'][0]['sim_time_s']:.1f} s simulated, "
              f"{len(rtf)} run(s), whole simulate() calls):",
              f"  real-time factor (wall) median {np.median(rtf):.1f}x (runs {', '.join(f'{x:.1f}' for x in rtf)})"
              f"  target >= {TARGETS['realtime_factor']:g}x: {_verdict(cl['target_met'])}",
              f"  real-time factor (CPU time) median {np.median(rtf_cpu):.1f}x "
              f"(runs {', '.join(f'{x:.1f}' for x in rtf_cpu)})"]
    if "reference" in cl:
        ref = cl["reference"]
        lines.append(f"  reference (Python) plant: {ref['realtime_factor']:.1f}x wall, "
                     f"{ref['realtime_factor_cpu']:.1f}x CPU; largest relative metric difference "
                     f"{ref['metric_difference']['largest_relative']:.2e}")
    return lines


def _cli_lines(report: dict) -> list[str]:
    lines = [f"CLI start-up (median of {report['cli_repeats']}, fresh processes; target < "
                 f"{TARGETS['cli_start_s']:g} s for --help):"]
    for name, e in report["cli"].items():
        help_s = "not installed" if e["help_s"] is None else f"{e['help_s']:.2f} s"
        ok = None if e["help_s"] is None else e["help_s"] < TARGETS["cli_start_s"]
        lines.append(f"  {name:<14} --help {help_s:>9} ({_verdict(ok)})   import {e['import_s']:.2f} s")
    return lines


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="benchmarks.closed_loop_speed", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True, help=f"output directory ({RESULT_FILE})")
    p.add_argument("--quick", action="store_true", help="reduced sizes (the test suite's run)")
    p.add_argument("--runs", type=int, default=3, help="closed-loop runs (median)")
    p.add_argument("--reference", action="store_true", help="also one closed-loop run on the Python plant")
    p.add_argument("--agreement", action="store_true",
                   help="metrics of Cases 1-3 (FT-LTVMPC) with both plants (slow)")
    p.add_argument("--no-cold-compile", action="store_true", help="skip the empty-cache compile measurement")
    p.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS),
                   help="parts to run (default: all)")
    return p


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.runs < 1:
        _parser().error(f"--runs: must be >= 1, got {args.runs}")
    quick = args.quick
    report = {"started": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "quick": quick,
              "load_average_start": [round(x, 2) for x in os.getloadavg()],
              "python_speed_ms": [round(python_speed_ms(), 2)], "machine": machine_info()}
    sections = set(args.sections)
    if "plant" in sections:
        report["plant"] = plant_timing(200 if quick else 2000)
        report["jit"] = jit_timing(cold=not (quick or args.no_cold_compile))
    if "closed_loop" in sections:
        runs = closed_loop_runs(1 if quick else args.runs, 4.0 if quick else None)
        closed = {"runs": runs, "realtime_factor_median": float(np.median([r["realtime_factor"] for r in runs])),
                  "realtime_factor_cpu_median": float(np.median([r["realtime_factor_cpu"] for r in runs]))}
        closed["target_met"] = None if quick else closed["realtime_factor_median"] >= TARGETS["realtime_factor"]
        if args.reference:
            ref = closed_loop_runs(1, 4.0 if quick else None, plant_rhs="python")[0]
            ref["metric_difference"] = metric_differences(runs[0]["metrics"], ref["metrics"])
            closed["reference"] = ref
        report["closed_loop"] = closed
    if args.agreement:
        report["agreement"] = agreement()
    if "cli" in sections:
        report["cli_repeats"] = 1 if quick else 3
        report["cli"] = cli_start(["awoisv-sim"] if quick else list(CLIS), report["cli_repeats"])
    if "controllers" in sections:
        report["controllers"] = controller_timing(60 if quick else 800, 20, 1 if quick else 3,
                                                  ["ltvmpc", "ft-ltvmpc", "nmpc"] if quick else
                                                  ["ltvmpc", "t-ltvmpc", "ft-ltvmpc", "nmpc", "cmpc"])
    report["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    report["python_speed_ms"].append(round(python_speed_ms(), 2))
    lines = report_lines(report)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / RESULT_FILE).write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
    print("\n".join(lines))
    print(f"-> {args.out / RESULT_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
