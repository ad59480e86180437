"""Files of the model study: CSV tables, PNG figures (matplotlib, Agg), summary.md/.json."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)
import numpy as np  # noqa: E402

from .character import NEUTRAL_SLOPE, character, line_slope, local_slopes, paper_rule  # noqa: E402
from .figure_eight import FigureEightResult  # noqa: E402
from .steady_state import SteadyState, Sweep  # noqa: E402

CASE_COLUMNS = ["sweep", "model", "theta_R_deg", "beta_R_deg", "v_target_m_s", "speed_m_s", "R_m",
                "beta_deg", "beta_plot_deg", "r_rad_s", "converged", "settle_time_s",
                "slope_rel_per_m_s", "character", "paper_rule", "agrees"]
LINE_COLUMNS = ["sweep", "model", "beta_R_deg", "R_min_speed_m", "R_max_speed_m",
                "line_slope_rel_per_m_s", "character", "paper_rule", "agrees"]
FIGURE_EIGHT_COLUMNS = ["t_s", "theta_R_deg", "beta_R_deg", "target_x_m", "target_y_m",
                        "model_x_m", "model_y_m", "model_psi_deg", "model_beta_deg", "model_r_rad_s",
                        "plant_x_m", "plant_y_m", "plant_psi_deg", "plant_beta_deg", "plant_r_rad_s",
                        "plant_speed_m_s"]
MODEL_LABELS = {"vbr": "v-beta-r model", "plant": "truth plant"}


def plot_angle_deg(sweep_name: str, beta: float) -> float:
    """Sideslip for plotting in deg; LaSM angles wrapped into [0, 180) (the paper plots -80 as 100)."""
    deg = math.degrees(beta)
    return deg % 180.0 if sweep_name == "LaSM" else deg


def classify(sweep: Sweep, results: list[SteadyState]) -> tuple[list[dict], list[dict]]:
    """Per-case rows (CASE_COLUMNS) and per-line rows (LINE_COLUMNS) of one sweep."""
    cases, lines = [], []
    for model in ("vbr", "plant"):
        for beta_deg in sweep.beta_R_deg:
            beta_R = math.radians(beta_deg)
            line = sorted((s for s in results if s.model == model and s.beta_R == beta_R),
                          key=lambda s: s.v_target)
            if not line:
                continue
            speeds = [s.v_target for s in line]
            radii = [s.radius for s in line]
            expected = paper_rule(sweep.theta_R, beta_R)
            slopes = local_slopes(speeds, radii, sweep.radius)
            for s, slope in zip(line, slopes):
                found = character(float(slope))
                cases.append({
                    "sweep": sweep.name, "model": model, "theta_R_deg": math.degrees(s.theta_R),
                    "beta_R_deg": beta_deg, "v_target_m_s": s.v_target, "speed_m_s": s.speed,
                    "R_m": s.radius, "beta_deg": math.degrees(s.beta),
                    "beta_plot_deg": plot_angle_deg(sweep.name, s.beta), "r_rad_s": s.r,
                    "converged": s.converged, "settle_time_s": s.settle_time,
                    "slope_rel_per_m_s": float(slope), "character": found, "paper_rule": expected,
                    "agrees": found == expected})
            slope = line_slope(speeds, radii, sweep.radius)
            found = character(slope)
            lines.append({"sweep": sweep.name, "model": model, "beta_R_deg": beta_deg,
                          "R_min_speed_m": radii[0], "R_max_speed_m": radii[-1],
                          "line_slope_rel_per_m_s": slope, "character": found,
                          "paper_rule": expected, "agrees": found == expected})
    return cases, lines


def write_csv(path: Path, columns: list[str], rows: list[dict]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in row.items()})


def write_figure_eight_csv(path: Path, result: FigureEightResult) -> None:
    m, p, k = result.model, result.plant, result.target
    data = np.column_stack([
        result.t, np.degrees(result.theta_R), np.degrees(result.beta_R), k["x"], k["y"],
        m["x"], m["y"], np.degrees(m["psi"]), np.degrees(m["beta"]), m["r"],
        p["x"], p["y"], np.degrees(p["psi"]), np.degrees(p["beta"]), p["r"], p["speed"]])
    np.savetxt(path, data, delimiter=",", header=",".join(FIGURE_EIGHT_COLUMNS), comments="",
               fmt="%.9g")


def plot_figure_eight(path: Path, result: FigureEightResult, title: str) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    m, p, k = result.model, result.plant, result.target
    ax = axes[0, 0]
    ax.plot(k["x"], k["y"], "k:", label="kinematic target")
    ax.plot(m["x"], m["y"], label=MODEL_LABELS["vbr"])
    ax.plot(p["x"], p["y"], "--", label=MODEL_LABELS["plant"])
    ax.set(xlabel="x [m]", ylabel="y [m]", title="(a) CG trajectory")
    ax.axis("equal")
    ax.legend()
    for ax, key, label, scale in ((axes[0, 1], "beta", "sideslip beta [deg]", 180.0 / math.pi),
                                  (axes[1, 0], "r", "yaw rate r [rad/s]", 1.0)):
        ax.plot(result.t, m[key] * scale, label=MODEL_LABELS["vbr"])
        ax.plot(result.t, p[key] * scale, "--", label=MODEL_LABELS["plant"])
        ax.set(xlabel="t [s]", ylabel=label)
        ax.legend()
    axes[0, 1].set_title("(b) sideslip")
    axes[1, 0].set_title("(c) yaw rate")
    ax = axes[1, 1]
    ax.plot(result.t, np.hypot(p["x"] - m["x"], p["y"] - m["y"]))
    ax.set(xlabel="t [s]", ylabel="|plant - model| [m]", title="(d) position difference")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sweep(path: Path, sweep: Sweep, cases: list[dict]) -> None:
    """R vs v and beta vs v, one colour per beta_R, solid = model, dashed = plant (paper Fig. 6)."""
    fig, (ax_r, ax_b) = plt.subplots(1, 2, figsize=(12, 4.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, beta_deg in enumerate(sweep.beta_R_deg):
        colour = colours[i % len(colours)]
        shown = plot_angle_deg(sweep.name, math.radians(beta_deg))
        label = f"beta_R = {beta_deg:g} deg" + (f" (as {shown:g})" if shown != beta_deg else "")
        for model, style in (("vbr", "-o"), ("plant", "--s")):
            rows = sorted((c for c in cases if c["model"] == model and c["beta_R_deg"] == beta_deg),
                          key=lambda c: c["v_target_m_s"])
            if not rows:
                continue
            v = [c["v_target_m_s"] for c in rows]
            ax_r.plot(v, [c["R_m"] for c in rows], style, color=colour,
                      label=f"{label}, {MODEL_LABELS[model]}", markersize=4)
            ax_b.plot(v, [c["beta_plot_deg"] for c in rows], style, color=colour, markersize=4)
    ax_r.axhline(sweep.radius, color="k", lw=0.8, ls=":")
    ax_r.set(xlabel="v [m/s]", ylabel="steady radius R [m]",
             title=f"{sweep.name}: R vs v (theta_R = arccot {sweep.radius:g})")
    ax_b.set(xlabel="v [m/s]", ylabel="steady sideslip beta [deg]"
             + (" (mod 180)" if sweep.name == "LaSM" else ""), title=f"{sweep.name}: beta vs v")
    ax_r.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def rule_summary(lines: list[dict]) -> dict:
    """Per sweep and model: does the paper's sign rule hold on every beta_R line?"""
    out: dict = {}
    for row in lines:
        entry = out.setdefault(row["sweep"], {}).setdefault(
            row["model"], {"lines": [], "rule_holds": True, "disagreements": []})
        entry["lines"].append({k: row[k] for k in ("beta_R_deg", "line_slope_rel_per_m_s",
                                                   "character", "paper_rule", "agrees")})
        if not row["agrees"]:
            entry["rule_holds"] = False
            entry["disagreements"].append(row["beta_R_deg"])
    return out


def write_summary(out_dir: Path, summary: dict) -> None:
    """summary.json (all numbers) and summary.md (the same, readable)."""
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=True))
    lines = ["# Model study: v-beta-r model vs truth plant", ""]
    s = summary["settings"]
    lines += [f"- run: {'quick (reduced)' if s['quick'] else 'full'}; vehicle `{s['vehicle']}`; "
              f"plant config `{s['plant_config']}`; wall time {summary['runtime_s']:.1f} s",
              "- model: awoisv_ros.dynamics.vbr_rhs with v held constant (Fx = 0); plant: "
              "awoisv_ros.sim.TruthPlant with SpeedController, measurement noise off", ""]
    lines += ["## Figure-eight (v = 15 m/s, |cot theta_R| = 40 m, beta_R = 30 deg)", "",
              "| variant | part | RMS beta diff [deg] | RMS r diff [rad/s] | RMS position diff [m] "
              "| max position diff [m] | model max abs beta [deg] | plant max abs beta [deg] |",
              "|---|---|---|---|---|---|---|---|"]
    for variant, entry in summary["figure_eight"].items():
        for part in ("circle_1", "circle_2", "all"):
            d = entry["metrics"][part]
            lines.append(f"| {variant} | {part} | {d['rms_beta_deg']:.3f} | {d['rms_yaw_rate_rad_s']:.4f} "
                         f"| {d['rms_position_m']:.2f} | {d['max_position_m']:.2f} "
                         f"| {d['model_max_abs_beta_deg']:.1f} | {d['plant_max_abs_beta_deg']:.1f} |")
    lines += ["", "Variants: `fixed` keeps beta_R = +30 deg on both circles (the second, right circle "
              "has theta_R < 0 < beta_R); `mirrored` uses beta_R = -30 deg on the right circle.", ""]
    for variant, entry in summary["figure_eight"].items():
        lines.append(f"- {variant}: {entry['note']}")
    lines += ["", f"## Steady-state sweeps (neutral when |dR/dv| / R_th < {NEUTRAL_SLOPE:g} per m/s)", ""]
    lines += ["| sweep | model | beta_R [deg] | R at min v [m] | R at max v [m] | slope [1/(m/s)] "
              "| character | paper rule | agrees |", "|---|---|---|---|---|---|---|---|---|"]
    for row in summary["lines"]:
        lines.append(f"| {row['sweep']} | {row['model']} | {row['beta_R_deg']:g} "
                     f"| {row['R_min_speed_m']:.4f} | {row['R_max_speed_m']:.4f} "
                     f"| {row['line_slope_rel_per_m_s']:+.5f} "
                     f"| {row['character']} | {row['paper_rule']} | {'yes' if row['agrees'] else 'NO'} |")
    lines += ["", "### Does the paper's sign rule hold?", ""]
    for sweep_name, models in summary["rule"].items():
        for model, entry in models.items():
            verdict = "holds on every line" if entry["rule_holds"] else \
                "fails for beta_R = " + ", ".join(f"{b:g}" for b in entry["disagreements"]) + " deg"
            lines.append(f"- {sweep_name}, {MODEL_LABELS[model]}: {verdict}")
    lines += ["", "### Notes", ""] + [f"- {note}" for note in summary["notes"]]
    not_converged = [c for c in summary["cases"] if not c["converged"]]
    lines += ["", f"Cases not settled within the time cap: {len(not_converged)}"]
    lines += ["", "Per-case table: steady_state.csv; per-line table: steering_character.csv.", ""]
    (out_dir / "summary.md").write_text("\n".join(lines))
