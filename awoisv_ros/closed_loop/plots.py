"""Figures of closed-loop runs (matplotlib, Agg): one run (awoisv-sim) and run comparisons (awoisv-cases).

Every function takes ClosedLoopResult objects (or their `series` dicts), writes one PNG and returns
its path. Angles are plotted in deg, errors in m and deg, times in ms. Wheel columns follow
VehicleParams.wheel_positions: axle 1 L, axle 1 R, ..., axle N L, axle N R.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
import numpy as np  # noqa: E402

DEG = 180.0 / np.pi
AXIS_LABELS = {"t": "time t (s)", "s": "arc length s (m)"}
PATH_SAMPLES = 2000
RUN_FIGURES = ("path", "heading", "errors", "beta_r", "wheels", "solver")


def _save(fig, path) -> Path:
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _reference_xy(path) -> np.ndarray:
    return path.position(np.linspace(0.0, path.length, PATH_SAMPLES))


def _wheel_columns(n_wheels: int) -> list[tuple[int, str]]:
    """(column, label) of the wheels of the first and last axle."""
    n_axles = n_wheels // 2
    return [(0, "axle 1 L"), (1, "axle 1 R"),
            (n_wheels - 2, f"axle {n_axles} L"), (n_wheels - 1, f"axle {n_axles} R")]


# ------------------------------------------------------------------------------------ one run
def plot_run(result, path, out_dir) -> list[Path]:
    """The six figures of one run (RUN_FIGURES) in out_dir; `path` is the scenario's ReferencePath."""
    out_dir = Path(out_dir)
    s = result.series
    t = s["t"]
    title = f"{result.scenario} / {result.controller}"
    files = []

    fig, ax = plt.subplots(figsize=(8, 5))
    ref = _reference_xy(path)
    ax.plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="reference")
    ax.plot(s["x"], s["y"], lw=1.2, label="vehicle CG")
    ax.set(xlabel="x (m)", ylabel="y (m)", title=f"{title}: path", aspect="equal")
    ax.legend()
    files.append(_save(fig, out_dir / "path.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, s["e_psi_ref"] * DEG, "k--", lw=1, label="e_psi_ref")
    ax.plot(t, s["e_psi"] * DEG, lw=1.2, label="e_psi")
    ax.set(xlabel=AXIS_LABELS["t"], ylabel="relative heading (deg)", title=f"{title}: relative heading")
    ax.legend()
    files.append(_save(fig, out_dir / "heading.png"))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, s["d"])
    a1.set(ylabel="lateral error d (m)", title=f"{title}: tracking errors")
    a2.plot(t, s["heading_error"] * DEG)
    a2.set(xlabel=AXIS_LABELS["t"], ylabel="heading error (deg)")
    files.append(_save(fig, out_dir / "errors.png"))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, s["beta"] * DEG, label="beta (plant)")
    a1.plot(t, s["beta_R"] * DEG, "--", lw=1, label="beta_R (command)")
    a1.set(ylabel="sideslip (deg)", title=f"{title}: sideslip and yaw rate")
    a1.legend()
    a2.plot(t, s["r"])
    a2.set(xlabel=AXIS_LABELS["t"], ylabel="yaw rate r (rad/s)")
    files.append(_save(fig, out_dir / "beta_r.png"))

    cols = _wheel_columns(s["wheel_cmd"].shape[1])
    fig, axes = plt.subplots(len(cols), 1, figsize=(8, 8), sharex=True)
    for ax, (j, label) in zip(axes, cols):
        ax.plot(t, s["wheel_cmd"][:, j] * DEG, lw=1, label="commanded")
        ax.plot(t, s["wheel_actual"][:, j] * DEG, "--", lw=1, label="actual")
        ax.set(ylabel=f"{label} (deg)")
    axes[0].set_title(f"{title}: wheel angles")
    axes[0].legend()
    axes[-1].set_xlabel(AXIS_LABELS["t"])
    files.append(_save(fig, out_dir / "wheels.png"))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, s["step_time_s"] * 1e3, lw=1, label="controller step")
    a1.plot(t, s["solve_time_s"] * 1e3, lw=1, label="solver")
    a1.set(ylabel="time (ms)", title=f"{title}: computation")
    a1.legend()
    a2.plot(t, s["iterations"], lw=1)
    a2.set(xlabel=AXIS_LABELS["t"], ylabel="solver iterations")
    files.append(_save(fig, out_dir / "solver.png"))
    return files


# ------------------------------------------------------------------------------------ comparisons
def plot_reference(path, file) -> Path:
    """Reference path (x-y), curvature and reference relative heading along s (Fig. 9a/11a)."""
    s = np.linspace(0.0, path.length, PATH_SAMPLES)
    xy = path.position(s)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 7), gridspec_kw={"height_ratios": [3, 2]})
    a1.plot(xy[:, 0], xy[:, 1], "k")
    a1.set(xlabel="x (m)", ylabel="y (m)", title="reference path", aspect="equal")
    a2.plot(s, path.curvature(s), label="curvature (1/m)")
    a2.set(xlabel=AXIS_LABELS["s"], ylabel="kappa (1/m)")
    twin = a2.twinx()
    twin.plot(s, path.e_psi_ref_at(s) * DEG, "C1", label="e_psi_ref (deg)")
    twin.set_ylabel("e_psi_ref (deg)")
    a2.legend(handles=a2.get_lines() + twin.get_lines(), loc="upper right")
    return _save(fig, file)


def plot_paths(results: dict, path, file) -> Path:
    """Reference path and each run's CG path; results: label -> ClosedLoopResult."""
    fig, ax = plt.subplots(figsize=(8, 5))
    ref = _reference_xy(path)
    ax.plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="reference")
    for label, res in results.items():
        ax.plot(res.series["x"], res.series["y"], lw=1, label=label)
    ax.set(xlabel="x (m)", ylabel="y (m)", title="path", aspect="equal")
    ax.legend()
    return _save(fig, file)


def plot_heading_tracking(results: dict, file, x: str = "t") -> Path:
    """Reference and tracked relative heading of each run against x ('t' or 's')."""
    fig, ax = plt.subplots(figsize=(9, 4))
    first = True
    for label, res in results.items():
        s = res.series
        if first:
            ax.plot(s[x], s["e_psi_ref"] * DEG, "k--", lw=1.2, label="reference")
            first = False
        ax.plot(s[x], s["e_psi"] * DEG, lw=1, label=label)
    ax.set(xlabel=AXIS_LABELS[x], ylabel="relative heading e_psi (deg)", title="relative heading tracking")
    ax.legend()
    return _save(fig, file)


def plot_error_curves(results: dict, file, x: str = "t") -> Path:
    """Lateral and heading error of each run against x."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for label, res in results.items():
        s = res.series
        a1.plot(s[x], s["d"], lw=1, label=label)
        a2.plot(s[x], s["heading_error"] * DEG, lw=1, label=label)
    a1.set(ylabel="lateral error d (m)", title="tracking errors")
    a2.set(xlabel=AXIS_LABELS[x], ylabel="heading error (deg)")
    a1.legend()
    return _save(fig, file)


def plot_beta_r(results: dict, file, x: str = "t") -> Path:
    """Sideslip (with the commanded beta_R dashed) and yaw rate of each run against x."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, (label, res) in enumerate(results.items()):
        s = res.series
        a1.plot(s[x], s["beta"] * DEG, f"C{i}", lw=1, label=label)
        a1.plot(s[x], s["beta_R"] * DEG, f"C{i}--", lw=0.7)
        a2.plot(s[x], s["r"], f"C{i}", lw=1, label=label)
    a1.set(ylabel="beta (deg), beta_R dashed", title="sideslip and yaw rate")
    a2.set(xlabel=AXIS_LABELS[x], ylabel="yaw rate r (rad/s)")
    a1.legend()
    return _save(fig, file)


def plot_yaw_rate(results: dict, file, x: str = "t") -> Path:
    """Yaw rate of each run against x (Fig. 11f)."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for label, res in results.items():
        ax.plot(res.series[x], res.series["r"], lw=1, label=label)
    ax.set(xlabel=AXIS_LABELS[x], ylabel="yaw rate r (rad/s)", title="yaw rate")
    ax.legend()
    return _save(fig, file)


def plot_wheel_angles(results: dict, file, x: str = "t") -> Path:
    """Commanded wheel angles of the first and last axle of each run (Fig. 11g)."""
    n_wheels = next(iter(results.values())).series["wheel_cmd"].shape[1]
    cols = _wheel_columns(n_wheels)
    fig, axes = plt.subplots(len(cols), 1, figsize=(9, 9), sharex=True)
    for ax, (j, wheel) in zip(axes, cols):
        for label, res in results.items():
            ax.plot(res.series[x], res.series["wheel_cmd"][:, j] * DEG, lw=1, label=label)
        ax.set(ylabel=f"{wheel} (deg)")
    axes[0].set_title("commanded wheel angles")
    axes[0].legend()
    axes[-1].set_xlabel(AXIS_LABELS[x])
    return _save(fig, file)


def plot_error_boxes(results: dict, file) -> Path:
    """Box plots of |lateral error| and |heading error| per run (Fig. 11d-e)."""
    labels = list(results)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.boxplot([np.abs(r.series["d"]) for r in results.values()], showfliers=False)
    a1.set(ylabel="|d| (m)", title="lateral error")
    a2.boxplot([np.abs(r.series["heading_error"]) * DEG for r in results.values()], showfliers=False)
    a2.set(ylabel="|heading error| (deg)", title="heading error")
    for ax in (a1, a2):
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=20)
    return _save(fig, file)


def plot_solver_boxes(results: dict, file, iterations: bool = True) -> Path:
    """Box plots of solver time and controller step time (log scale) and, optionally, iterations."""
    labels = list(results)
    n = 3 if iterations else 2
    fig, axes = plt.subplots(1, n, figsize=(4.5 * n, 4))
    for ax, key, name in ((axes[0], "solve_time_s", "solver time"), (axes[1], "step_time_s", "controller step")):
        ax.boxplot([np.maximum(r.series[key] * 1e3, 1e-3) for r in results.values()])
        ax.set(ylabel="time (ms)", title=name, yscale="log")
        ax.axhline(20.0, color="r", lw=0.8, ls=":", label="control period 20 ms")
        ax.legend(loc="upper left", fontsize=8)
    if iterations:
        axes[2].boxplot([r.series["iterations"] for r in results.values()])
        axes[2].set(ylabel="iterations", title="solver iterations")
    for ax in axes:
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=20)
    return _save(fig, file)
