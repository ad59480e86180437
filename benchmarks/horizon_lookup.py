"""Horizon lookup timing: ReferencePath.horizon (N = 20 stages) on a curved path, per call.

    python -m benchmarks.horizon_lookup [--calls 2000] [--out DIR]

Prints the median and p99 of one lookup (target: median below 50 us, a small part of the
20 ms period; this was a timed unit test before, which failed on a loaded machine) and writes
horizon_lookup.json into DIR when given.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from awoisv_ros.frenet import ReferencePath

TARGET_MEDIAN_US = 50.0


def curved_path() -> ReferencePath:
    """Straight, two periods of sinusoidal curvature (R_min 25 m), straight: 150 m."""
    return ReferencePath.from_segments([
        {"type": "straight", "length": 10.0},
        {"type": "sinusoidal_curvature", "length": 120.0, "periods": 2, "radius_min": 25.0,
         "e_psi_ref_deg": {"amplitude": 20.0, "periods": 2, "phase_deg": 90.0}, "v_ref": 6.0},
        {"type": "straight", "length": 20.0, "e_psi_ref_deg": 20.0, "v_ref": {"from": 6.0, "to": 2.0}},
    ], speed=6.0)


def measure(calls: int) -> np.ndarray:
    """Wall time of each of `calls` lookups at s spread over the path, in us."""
    path = curved_path()
    s = np.linspace(1.0, path.length - 30.0, calls)
    out = np.empty(calls)
    for k in range(calls):
        t0 = time.perf_counter()
        path.horizon(float(s[k]), 5.0, 0.25, 20)
        out[k] = (time.perf_counter() - t0) * 1e6
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks.horizon_lookup", description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    measure(100)   # warm-up (caches, first-call allocations)
    us = measure(args.calls)
    result = {"calls": args.calls, "median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)),
              "max_us": float(us.max()), "target_median_us": TARGET_MEDIAN_US}
    print(f"horizon lookup (N = 20): median {result['median_us']:.1f} us, p99 {result['p99_us']:.1f} us, "
          f"max {result['max_us']:.1f} us over {args.calls} calls (target median < {TARGET_MEDIAN_US:.0f} us: "
          f"{'met' if result['median_us'] < TARGET_MEDIAN_US else 'NOT met'})")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "horizon_lookup.json").write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
