"""`awoisv-model-study`: figure-eight check and LoSM/LaSM steady-state sweeps (paper Sec. 3.3).

Writes into --out: figure_eight*.csv/png, steady_state.csv, steering_character.csv,
steady_state_LoSM.png, steady_state_LaSM.png, summary.md and summary.json.
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from tqdm import tqdm

from ..resources import describe
from ..sim import PlantConfig, default_plant_file
from ..vehicle import VehicleParams, default_vehicle_file
from . import report
from .character import NEUTRAL_SLOPE
from .figure_eight import figure_eight_steps, run_figure_eight
from .steady_state import LASM_SWEEP, LOSM_SWEEP, Sweep, run_sweep

QUICK_LOOPS = 0.1            # fraction of each figure-eight circle in --quick
QUICK_SPEEDS = (2.0, 4.0)    # m/s
QUICK_BETAS = {"LoSM": (30.0, -30.0), "LaSM": (85.0, -85.0)}  # deg
QUICK_PLANT_T_MAX = 12.0     # s, cap of a plant steady-state run in --quick (30 s otherwise)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="awoisv-model-study", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("results/model_study"), help="output directory")
    p.add_argument("--quick", action="store_true", help="reduced set for tests (a few seconds)")
    p.add_argument("--vehicle", type=Path, default=None,
                   help=f"vehicle YAML (default: {describe('config/vehicle_4axle.yaml')})")
    p.add_argument("--plant-config", type=Path, default=None,
                   help=f"plant YAML (default: {describe('config/plant.yaml')})")
    return p


def _sweeps(quick: bool) -> list[Sweep]:
    if not quick:
        return [LOSM_SWEEP, LASM_SWEEP]
    return [Sweep(s.name, s.theta_R, QUICK_BETAS[s.name], QUICK_SPEEDS) for s in (LOSM_SWEEP, LASM_SWEEP)]


def _figure_eight_note(metrics: dict) -> str:
    second = metrics["circle_2"]
    first = metrics["circle_1"]
    text = (f"circle 1: RMS beta diff {first['rms_beta_deg']:.2f} deg, RMS r diff "
            f"{first['rms_yaw_rate_rad_s']:.4f} rad/s; circle 2: {second['rms_beta_deg']:.2f} deg, "
            f"{second['rms_yaw_rate_rad_s']:.4f} rad/s")
    for label in ("model", "plant"):
        peak = second[f"{label}_max_abs_beta_deg"]
        if peak > 90.0:
            text += (f"; the {'v-beta-r model' if label == 'model' else 'truth plant'} spins out on "
                     f"circle 2 (|beta| reaches {peak:.0f} deg), so the differences there measure a "
                     f"loss of stability, not model error")
    return text


def _notes(lines: list[dict], cases: list[dict]) -> list[str]:
    notes = []
    for model in ("vbr", "plant"):
        for row in lines:
            if row["sweep"] == "LaSM" and row["model"] == model and row["beta_R_deg"] == 90.0:
                notes.append(
                    f"beta_R = 90 deg ({report.MODEL_LABELS[model]}): C0 = 0, the ICR lies on the body "
                    f"x axis, the lateral counterpart of beta_R = 0 (the input bounding LaSDM/LaSM); the "
                    f"paper's literal rule (beta_R > 0) says {row['paper_rule']}, measured "
                    f"{row['character']} (slope {row['line_slope_rel_per_m_s']:+.5f} per m/s).")
    for sweep in ("LoSM", "LaSM"):
        for model in ("vbr", "plant"):
            rows = [c for c in cases if c["sweep"] == sweep and c["model"] == model]
            betas = sorted({c["beta_R_deg"] for c in rows})
            if not rows or len({c["v_target_m_s"] for c in rows}) < 2:
                continue
            falling = 0
            for b in betas:
                line = sorted((c for c in rows if c["beta_R_deg"] == b), key=lambda c: c["v_target_m_s"])
                falling += line[-1]["beta_plot_deg"] < line[0]["beta_plot_deg"]
            notes.append(f"{sweep}, {report.MODEL_LABELS[model]}: steady beta falls with v on {falling} of "
                         f"{len(betas)} beta_R lines (the paper: LoSM falls, LaSM rises).")
    notes.append(f"Classification threshold: |dR/dv| / R_th < {NEUTRAL_SLOPE:g} per m/s is neutral; per-case "
                 "slopes use np.gradient (one-sided at the end speeds), per-line slopes a linear fit.")
    notes.append("The plant starts each steady-state case from the model's steady (beta, r); it settles "
                 "to its own equilibrium (see steady_state.csv: converged, settle_time_s).")
    return notes


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    started = time.perf_counter()
    try:
        vehicle = VehicleParams.from_yaml(args.vehicle)
        config = PlantConfig.from_yaml(args.plant_config)
    except ValueError as exc:
        parser.error(str(exc))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    loops = QUICK_LOOPS if args.quick else 1.0
    sweeps = _sweeps(args.quick)

    summary_eight = {}
    steps = figure_eight_steps(loops)
    with tqdm(total=2 * steps, desc="figure-eight", unit="step") as bar:
        for variant, mirrored in (("fixed", False), ("mirrored", True)):
            result = run_figure_eight(vehicle, config, loops=loops, mirrored=mirrored, progress=bar)
            suffix = "" if variant == "fixed" else "_mirrored"
            report.write_figure_eight_csv(out / f"figure_eight{suffix}.csv", result)
            report.plot_figure_eight(out / f"figure_eight{suffix}.png", result,
                                     f"Figure-eight, beta_R {variant}: v-beta-r model vs truth plant")
            summary_eight[variant] = {"metrics": result.metrics, "note": _figure_eight_note(result.metrics)}

    cases, lines = [], []
    total = sum(len(s.beta_R_deg) * len(s.speeds) for s in sweeps)
    plant_t_max = QUICK_PLANT_T_MAX if args.quick else 30.0
    with tqdm(total=total, desc="steady-state sweeps", unit="case") as bar:
        for sweep in sweeps:
            results = run_sweep(vehicle, config, sweep, progress=bar, plant_t_max=plant_t_max)
            sweep_cases, sweep_lines = report.classify(sweep, results)
            report.plot_sweep(out / f"steady_state_{sweep.name}.png", sweep, sweep_cases)
            cases += sweep_cases
            lines += sweep_lines
    report.write_csv(out / "steady_state.csv", report.CASE_COLUMNS, cases)
    report.write_csv(out / "steering_character.csv", report.LINE_COLUMNS, lines)

    summary = {
        "settings": {"quick": args.quick, "vehicle": str(args.vehicle or default_vehicle_file()),
                     "plant_config": str(args.plant_config or default_plant_file()), "figure_eight_loops": loops,
                     "neutral_slope_per_m_s": NEUTRAL_SLOPE,
                     "sweeps": {s.name: {"theta_R_deg": math.degrees(s.theta_R),
                                         "beta_R_deg": list(s.beta_R_deg), "speeds_m_s": list(s.speeds)}
                                for s in sweeps}},
        "figure_eight": summary_eight,
        "lines": lines,
        "rule": report.rule_summary(lines),
        "cases": cases,
        "notes": _notes(lines, cases),
    }
    summary["runtime_s"] = time.perf_counter() - started
    report.write_summary(out, summary)
    print(f"model study written to {out} in {summary['runtime_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
