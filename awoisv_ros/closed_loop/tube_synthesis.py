"""Offline tube synthesis from data: disturbance box W from closed-loop runs, then the RPI table.

W is the 99th percentile, per component of (d, e_psi, beta, r), of the one-step (control period)
prediction error of the controller's linearised model against the truth plant, measured on LTVMPC
runs of Case 1 (5 m/s) and Case 3 with measurement noise off (noise is handled by the filter and
the re-centring rule, not by the tube). The table is written to --out; the table shipped with the
package (data/tube_table.json, which the controllers load) is replaced only with --overwrite-shipped.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..control import MpcConfig
from ..control.discretization import zoh
from ..control.prediction_model import FrenetModel
from ..control.tube import synthesize
from ..frenet import load_scenario
from ..resources import describe, shipped_paths
from ..sim import PlantConfig
from ..vehicle import VehicleParams
from .runner import simulate

PERCENTILE = 99.0


def one_step_errors(result, scenario, model: FrenetModel, dt: float) -> np.ndarray:
    """(n-1, 4) one-step prediction errors of (d, e_psi, beta, r) along a recorded run."""
    s = result.series
    x = np.column_stack([s["s"], s["d"], s["e_psi"], s["beta"], s["r"]])
    u = np.column_stack([s["theta_R"], s["beta_R"]])
    errors = []
    for k in range(len(x) - 1):
        kappa = float(scenario.path.curvature(x[k, 0]))
        f0, a, b = model.linearize(x[k], u[k], kappa, float(s["v"][k]))
        ad, bd, cd = zoh(a[0], b[0], f0[0] - a[0] @ x[k] - b[0] @ u[k], [dt])
        pred = ad[0] @ x[k] + bd[0] @ u[k] + cd[0]
        err = x[k + 1] - pred
        err[2] = np.remainder(err[2] + np.pi, 2 * np.pi) - np.pi
        errors.append(err[1:])
    return np.asarray(errors)


def estimate_disturbance(vehicle: VehicleParams, cfg: MpcConfig, duration: float | None = None,
                         progress: bool = True) -> np.ndarray:
    """Per-step disturbance half-widths on (d, e_psi, beta, r) from LTVMPC runs (see module doc)."""
    plant_cfg = PlantConfig.from_yaml().with_changes(measurement_noise=False)
    model = FrenetModel(vehicle)
    samples = []
    for name, speed in (("case1", 5.0), ("case3", None)):
        scenario = load_scenario(name, speed=speed)
        result = simulate(scenario, "ltvmpc", vehicle, cfg, plant_cfg, duration, progress)
        moving = np.abs(result.series["v"][:-1]) > 0.5
        samples.append(one_step_errors(result, scenario, model, cfg.control_period)[moving])
    return np.percentile(np.abs(np.concatenate(samples)), PERCENTILE, axis=0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="awoisv-tube-synthesis",
                                 description="Estimate W from plant runs and write the RPI tube table.")
    ap.add_argument("--duration", type=float, default=None, help="s per run (default: whole scenario)")
    ap.add_argument("--out", type=Path, required=True,
                    help="JSON file to write the table to (the shipped table the controllers load: "
                         f"{describe('data/tube_table.json')})")
    ap.add_argument("--overwrite-shipped", action="store_true",
                    help="allow --out to replace the table shipped with the package")
    args = ap.parse_args(argv)
    if args.out.resolve().parent in shipped_paths() and not args.overwrite_shipped:
        ap.error(f"--out {args.out} is the table shipped with the package; "
                 "add --overwrite-shipped to replace it")
    vehicle, cfg = VehicleParams.default(), MpcConfig.from_yaml()
    w = estimate_disturbance(vehicle, cfg, args.duration)
    print("W (p%.0f one-step error): d %.5f m, e_psi %.5f rad, beta %.5f rad, r %.5f rad/s" % (PERCENTILE, *w))
    table = synthesize(vehicle, cfg, w)
    table.save(args.out)
    for v, h in zip(table.speeds, table.half_widths):
        print(f"v = {v:4.1f} m/s  E: d {h[1]:.4f} m  e_psi {h[2]:.4f} rad  beta {h[3]:.4f} rad  r {h[4]:.4f} rad/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
