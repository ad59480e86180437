"""Cold-cache cost of the FT-LTVMPC step's pieces: each timed right after an NMPC step (whose
casadi/IPOPT evaluation sweeps the caches, as other work does between the node's 20 ms steps) and
back to back (warm), per call.

    python -m benchmarks.cold_cache [--steps 200] [--out DIR]

Pieces: numpy.linalg.inv and the LAPACK inverse the error filter uses (error_filter.lapack_inverse)
on the filter's 5 x 5 innovation covariance, one filter update, the ZOH matrix exponentials of one
step (discretization.zoh, which calls scipy's compiled expm core) and the same exponentials through
the public scipy.linalg.expm, and the whole FT-LTVMPC step. Prints the median per call (us) cold
and warm; writes cold_cache.json into DIR when given. A figure for docs/results.md, not a target.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import awoisv_ros  # noqa: F401  (first: single-threaded BLAS before numpy loads, as every entry point)

# isort: split
import numpy as np

RESULT_FILE = "cold_cache.json"


def _pieces(vehicle, mpc, pairs):
    """name -> callable(i) for the i-th replayed pair."""
    from scipy.linalg import expm

    from awoisv_ros.control import make_controller
    from awoisv_ros.control.discretization import augmented, zoh
    from awoisv_ros.control.error_filter import FilteredError, lapack_inverse

    ft = make_controller("ft-ltvmpc", vehicle, mpc)
    filt = FilteredError(mpc.kalman_process_var, mpc.kalman_measurement_var, mpc.hysteresis)
    s = filt.kf.P + filt.kf.R
    rng = np.random.default_rng(0)
    errors = 0.01 * rng.standard_normal((len(pairs), 5))
    a_e, drive = 0.95 * np.eye(5), np.zeros(5)
    x = np.array([0.0, 0.05, 0.02, 0.01, 0.05])
    u = np.array([0.02, 0.01])
    a, b, c, _ = ft.model.linearize_affine(x, u, 0.02, 5.0)
    steps = [mpc.mpc_period, mpc.control_period]
    batch = np.array(steps)[:, None, None] * augmented(a, b, c)[None]
    return {
        "numpy.linalg.inv (5x5)": lambda i: np.linalg.inv(s),
        "lapack_inverse (5x5)": lambda i: lapack_inverse(s),
        "filter update": lambda i: filt.update(errors[i], a_e, drive),
        "zoh (two step lengths)": lambda i: zoh(a, b, c, steps),
        "scipy.linalg.expm (same)": lambda i: expm(batch),
        "ft-ltvmpc step": lambda i: ft.step(*pairs[i]),
    }


def measure(steps: int) -> dict:
    """{piece: {"cold_us", "warm_us"}} medians over `steps` replayed Case 2 inputs."""
    from awoisv_ros.closed_loop.bench import record_inputs
    from awoisv_ros.control import MpcConfig, make_controller
    from awoisv_ros.frenet import load_scenario
    from awoisv_ros.sim import PlantConfig
    from awoisv_ros.vehicle import VehicleParams

    vehicle, mpc = VehicleParams.default(), MpcConfig.from_yaml()
    pairs = record_inputs(load_scenario("case2", speed=5.0), "ltvmpc", steps, vehicle, mpc, PlantConfig.from_yaml())
    nmpc = make_controller("nmpc", vehicle, mpc)
    pieces = _pieces(vehicle, mpc, pairs)
    cold = {name: [] for name in pieces}
    for i, pair in enumerate(pairs):
        for name, fn in pieces.items():
            nmpc.step(*pair)
            t0 = time.perf_counter()
            fn(i)
            cold[name].append(time.perf_counter() - t0)
    pieces = _pieces(vehicle, mpc, pairs)   # fresh controller and filter for the warm pass
    warm = {}
    for name, fn in pieces.items():
        times = []
        for i in range(len(pairs)):
            t0 = time.perf_counter()
            fn(i)
            times.append(time.perf_counter() - t0)
        warm[name] = times
    skip = min(20, steps // 2)
    return {name: {"cold_us": float(np.median(cold[name][skip:]) * 1e6),
                   "warm_us": float(np.median(warm[name][skip:]) * 1e6)} for name in cold}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.cold_cache", description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200, help="replayed controller inputs (>= 40)")
    parser.add_argument("--out", type=Path, help="output directory (cold_cache.json)")
    args = parser.parse_args(argv)
    if args.steps < 40:
        parser.error(f"--steps: must be >= 40, got {args.steps}")
    result = measure(args.steps)
    print(f"{'piece':<26} {'cold us':>9} {'warm us':>9}   (median per call; cold = right after an NMPC step)")
    for name, r in result.items():
        print(f"{name:<26} {r['cold_us']:9.1f} {r['warm_us']:9.1f}")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / RESULT_FILE).write_text(json.dumps({"steps": args.steps, "pieces": result}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
