"""Figures of tracking runs shared by the offline plots, the bag report and awoisv-compare (matplotlib, Agg).

A run is a `RunData`: per-control-step arrays in SI units and rad, keyed like the offline closed
loop's series: t (s), d (m), heading_error, e_psi, e_psi_ref, theta_R, beta_R, beta (rad), r (rad/s),
x, y, s (m), v, v_ref (m/s), wheel_cmd, wheel_actual ((n, 2N) rad, wheel order axle 1 left, axle 1
right, ..., axle N right), solve_time_s, step_time_s (s), iterations. Only t, d and heading_error are
required; a panel without its data says so on the figure. Every builder returns a matplotlib Figure
(`save` writes and closes it). One label style: "quantity symbol [unit]", angles in deg (yaw rate
deg/s), solver times in ms.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from .metrics import CONTROLLER_DISPLAY  # noqa: E402,F401  (re-exported: names on the figures)

DEG = 180.0 / np.pi
DPI = 110
CONTROL_PERIOD_S = 0.02   # default control period line on the solver plots, s
PATH_SAMPLES = 2000
CONTROLLER_COLORS = {"ltvmpc": "C0", "t-ltvmpc": "C1", "ft-ltvmpc": "C2", "nmpc": "C3", "cmpc": "C4"}
LABELS = {
    "t": "time t [s]", "s": "arc length s [m]", "x": "x [m]", "y": "y [m]",
    "d": "lateral error d [m]", "abs_d": "|lateral error d| [m]",
    "heading_error": r"heading error $e_\psi - e_{\psi,ref}$ [deg]",
    "abs_heading_error": r"|heading error $e_\psi - e_{\psi,ref}$| [deg]",
    "e_psi": r"relative heading $e_\psi$ [deg]", "beta": r"sideslip $\beta$ [deg]",
    "r": "yaw rate r [deg/s]", "theta_R": r"$\theta_R$ [deg]", "beta_R": r"$\beta_R$ [deg]",
    "wheel": r"wheel angle $\delta$ [deg]", "time_ms": "time [ms]", "iterations": "solver iterations [-]",
    "v": "speed v [m/s]",
}
WHISKER_RULE = ("box: quartiles and median; whiskers: last sample within 1.5 IQR of the box; "
                "dots: samples beyond (outliers); red diamond: maximum (the table's max)")
MODE_MIN_LENGTH = 5.0   # m: shorter motion-mode spans get a boundary tick but no label


@dataclass
class RunData:
    """One run to plot: its per-step series (see module doc) and where it came from."""

    series: dict
    scenario: str = ""
    controller: str = ""          # controller key (ft-ltvmpc, ...) or a free name
    label: str = ""               # legend entry (default: the controller's display name)
    path: object = None           # the scenario's ReferencePath (segments -> motion modes), if known
    path_xy: np.ndarray | None = None   # reference polyline (x, y) when no ReferencePath is known
    control_period_s: float = CONTROL_PERIOD_S
    source: str = ""              # file or directory it was read from
    notes: list = field(default_factory=list)

    def __post_init__(self):
        if not self.label:
            self.label = display_name(self.controller) or self.scenario or "run"

    def has(self, key: str) -> bool:
        value = self.series.get(key)
        return value is not None and np.size(value) > 0 and len(value) == len(self.series["t"])

    def reference_xy(self) -> np.ndarray | None:
        if self.path is not None:
            return self.path.position(np.linspace(0.0, self.path.length, PATH_SAMPLES))
        return self.path_xy

    def xy(self) -> np.ndarray | None:
        """Vehicle CG (x, y) per step: recorded, or rebuilt from (s, d) on the reference path."""
        if self.has("x") and self.has("y"):
            return np.column_stack([self.series["x"], self.series["y"]])
        if self.path is not None and self.has("s"):
            return np.asarray(self.path.cartesian(self.series["s"], self.series["d"]), dtype=float).reshape(-1, 2)
        return None


def display_name(controller: str) -> str:
    return CONTROLLER_DISPLAY.get(controller, controller)


def title_of(runs: list[RunData]) -> str:
    """'<scenario> / <controller>' of one run; scenarios and controllers of several, once each."""
    scenarios = list(dict.fromkeys(r.scenario for r in runs if r.scenario)) or ["unknown scenario"]
    controllers = list(dict.fromkeys(display_name(r.controller) for r in runs if r.controller)) or ["controller ?"]
    return f"{', '.join(scenarios)} / {', '.join(controllers)}"


def colors(runs: list[RunData]) -> list[str]:
    """A fixed colour per controller (the same in every figure) when the controllers differ, else C0, C1, ..."""
    keys = [r.controller for r in runs]
    if len(set(keys)) == len(keys) and all(k in CONTROLLER_COLORS for k in keys):
        return [CONTROLLER_COLORS[k] for k in keys]
    return [f"C{i % 10}" for i in range(len(runs))]


def save(fig, path) -> Path:
    """Write `fig` as PNG to `path` and close it."""
    path = Path(path)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def _x(run: RunData, x: str) -> np.ndarray:
    return run.series[x] if x == "t" or run.has(x) else run.series["t"]


def _missing(ax, what: str) -> None:
    ax.text(0.5, 0.5, f"{what}: not recorded", transform=ax.transAxes, ha="center", va="center", color="0.4")


def _legend(ax, **kw) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, **kw)


def _finish(fig, axes, title: str, xlabel: str) -> None:
    axes[0].set_title(title)
    axes[-1].set_xlabel(xlabel)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()


# ------------------------------------------------------------------------------------ trajectory
def motion_mode_spans(path) -> list[tuple[float, float, str]]:
    """(s_start, s_end, mode name) of the path's segments with consecutive equal modes merged; the
    mode is the segment's Table-1 label (its intended mode, checked against the geometry on loading)."""
    spans = []
    for span in getattr(path, "segments", ()) or ():
        mode = (span.segment.mode or span.segment.implied_mode()).name
        if spans and spans[-1][2] == mode:
            spans[-1] = (spans[-1][0], span.end, mode)
        else:
            spans.append((span.start, span.end, mode))
    return spans


def label_motion_modes(ax, path) -> None:
    """Boundary ticks and mode names of the path's motion-mode spans on an x-y axes."""
    spans = motion_mode_spans(path)
    if not spans:
        return
    span_xy = np.ptp(path.position(np.linspace(0.0, path.length, 200)), axis=0).max()
    offset = 0.04 * span_xy
    for i, (s0, s1, mode) in enumerate(spans):
        if i:   # boundary tick across the path
            (bx, by), psi = path.position(s0), float(path.heading(s0))
            n = np.array([-np.sin(psi), np.cos(psi)]) * offset * 0.5
            ax.plot([bx - n[0], bx + n[0]], [by - n[1], by + n[1]], color="0.35", lw=1.0)
        if s1 - s0 < MODE_MIN_LENGTH:
            continue
        sm = 0.5 * (s0 + s1)
        (mx, my), psi = path.position(sm), float(path.heading(sm))
        side = 1.0 if i % 2 == 0 else -1.0   # alternate sides so neighbouring labels do not collide
        ax.annotate(mode, (mx, my), (mx - side * np.sin(psi) * offset, my + side * np.cos(psi) * offset),
                    fontsize=7, ha="center", va="center", color="0.2",
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="0.6", lw=0.5, alpha=0.85))


def _inset_corner(ax, points: np.ndarray) -> list[float]:
    """Inset rectangle (axes fraction) in the corner that covers the fewest plotted points."""
    trans = ax.transData + ax.transAxes.inverted()
    frac = trans.transform(points)
    size = 0.36
    best, corner = None, None
    for x0 in (0.02, 1.0 - size - 0.02):
        for y0 in (0.02, 1.0 - size - 0.02):
            inside = np.count_nonzero((frac[:, 0] > x0) & (frac[:, 0] < x0 + size)
                                      & (frac[:, 1] > y0) & (frac[:, 1] < y0 + size))
            if best is None or inside < best:
                best, corner = inside, [x0, y0, size, size]
    return corner


def trajectory_figure(runs: list[RunData]):
    """Reference path with motion-mode segments labelled, vehicle CG path (one run: coloured by |d|;
    several: one colour per run), start/end markers and a zoom inset where |d| is largest."""
    fig, ax = plt.subplots(figsize=(9, 6.5))
    first = runs[0]
    ref = next((r.reference_xy() for r in runs if r.reference_xy() is not None), None)
    if ref is not None:
        ax.plot(ref[:, 0], ref[:, 1], color="k", lw=0.8, ls="--", label="reference", zorder=2)
    paths = [(r, r.xy()) for r in runs]
    paths = [(r, xy) for r, xy in paths if xy is not None and len(xy)]
    if not paths:
        _missing(ax, "vehicle position")
    worst = None   # (|d|, run, index)
    single = len(runs) == 1
    for (run, xy), color in zip(paths, colors([r for r, _ in paths])):
        abs_d = np.abs(run.series["d"])
        if single:
            seg = np.stack([xy[:-1], xy[1:]], axis=1)
            lc = LineCollection(seg, cmap="viridis", linewidths=2.2, zorder=3)
            lc.set_array(0.5 * (abs_d[:-1] + abs_d[1:]))
            ax.add_collection(lc)
            fig.colorbar(lc, ax=ax, label=LABELS["abs_d"], shrink=0.8)
        else:
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=1.2, label=run.label, zorder=3)
        k = int(np.argmax(abs_d))
        if worst is None or abs_d[k] > worst[0]:
            worst = (float(abs_d[k]), run, k, xy)
    if paths:
        xy0 = paths[0][1]
        ax.plot(*xy0[0], marker="o", ms=8, color="g", ls="none", label="start", zorder=4)
        for i, (run, xy) in enumerate(paths):
            ax.plot(*xy[-1], marker="s", ms=7, color="r", ls="none", zorder=4,
                    label=f"end (t = {run.series['t'][-1]:.1f} s)" if i == 0 else None)
    if first.path is not None:
        label_motion_modes(ax, first.path)
    ax.set(xlabel=LABELS["x"], ylabel=LABELS["y"], aspect="equal")
    ax.autoscale_view()
    ax.apply_aspect()
    ax.grid(True, alpha=0.3)
    title = f"{title_of(runs)}: trajectory"
    if worst is not None:
        dmax, run, k, xy = worst
        title += f"\nmax |d| = {dmax:.3f} m at t = {run.series['t'][k]:.1f} s" + ("" if single else f" ({run.label})")
        half = float(np.clip(12.0 * dmax, 0.5, 25.0))   # m: the error is about 1/12 of the inset's width
        cx, cy = xy[k]
        ax.plot(cx, cy, marker="x", color="r", ms=8, zorder=5)
        axins = ax.inset_axes(_inset_corner(ax, np.vstack([p for _, p in paths] + ([ref] if ref is not None else []))))
        if ref is not None:
            axins.plot(ref[:, 0], ref[:, 1], color="k", lw=0.8, ls="--", label="reference")
        for (r, p), color in zip(paths, colors([r for r, _ in paths])):
            axins.plot(p[:, 0], p[:, 1], color=color, lw=1.4, label="vehicle CG" if single else r.label)
        axins.legend(fontsize=6, loc="lower right")
        axins.plot(cx, cy, marker="x", color="r", ms=8)
        axins.set(xlim=(cx - half, cx + half), ylim=(cy - half, cy + half), aspect="equal")
        axins.tick_params(labelsize=6)
        axins.set_title(f"zoom at max |d| ({2 * half:.1f} m wide)", fontsize=7)
        ax.indicate_inset_zoom(axins, edgecolor="0.3")
    ax.set_title(title)
    _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=min(len(runs) + 3, 6))
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------ time series
def errors_figure(runs: list[RunData], x: str = "t"):
    """Lateral error d and heading error of each run."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for run, color in zip(runs, colors(runs)):
        xs = _x(run, x)
        a1.plot(xs, run.series["d"], color=color, lw=1, label=run.label)
        a2.plot(xs, run.series["heading_error"] * DEG, color=color, lw=1, label=run.label)
    for ax in (a1, a2):
        ax.axhline(0.0, color="k", lw=0.5)
    a1.set_ylabel(LABELS["d"])
    a2.set_ylabel(LABELS["heading_error"])
    _legend(a1)
    _finish(fig, (a1, a2), f"{title_of(runs)}: tracking errors", LABELS[x])
    return fig


def heading_figure(runs: list[RunData], x: str = "t"):
    """Reference relative heading e_psi_ref (dashed black, of the first run) and each run's e_psi."""
    fig, ax = plt.subplots(figsize=(9, 4))
    first = runs[0]
    if first.has("e_psi_ref"):
        ax.plot(_x(first, x), first.series["e_psi_ref"] * DEG, "k--", lw=1.2, label=r"reference $e_{\psi,ref}$")
    for run, color in zip(runs, colors(runs)):
        if run.has("e_psi"):
            ax.plot(_x(run, x), run.series["e_psi"] * DEG, color=color, lw=1, label=run.label)
    ax.set_ylabel(LABELS["e_psi"])
    _legend(ax)
    _finish(fig, [ax], f"{title_of(runs)}: relative heading", LABELS[x])
    return fig


def sideslip_yaw_figure(runs: list[RunData], x: str = "t"):
    """Sideslip beta (solid) with the commanded beta_R (dashed), and the yaw rate."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    single = len(runs) == 1
    for run, color in zip(runs, colors(runs)):
        xs = _x(run, x)
        if run.has("beta"):
            a1.plot(xs, run.series["beta"] * DEG, color=color, lw=1, label=f"{run.label}: " + r"$\beta$ (vehicle)")
        if run.has("beta_R"):
            a1.plot(xs, run.series["beta_R"] * DEG, color="k" if single else color, ls="--", lw=0.8,
                    label=f"{run.label}: " + r"$\beta_R$ (command)")
        if run.has("r"):
            a2.plot(xs, run.series["r"] * DEG, color=color, lw=1, label=run.label)
    if not a1.lines:
        _missing(a1, "sideslip")
    if not a2.lines:
        _missing(a2, "yaw rate")
    a1.set_ylabel(LABELS["beta"])
    a2.set_ylabel(LABELS["r"])
    _legend(a1, ncol=2 if len(runs) > 1 else 1)
    _finish(fig, (a1, a2), f"{title_of(runs)}: sideslip and yaw rate", LABELS[x])
    return fig


def yaw_rate_figure(runs: list[RunData], x: str = "t"):
    """Yaw rate of each run."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for run, color in zip(runs, colors(runs)):
        if run.has("r"):
            ax.plot(_x(run, x), run.series["r"] * DEG, color=color, lw=1, label=run.label)
    if not ax.lines:
        _missing(ax, "yaw rate")
    ax.set_ylabel(LABELS["r"])
    _legend(ax)
    _finish(fig, [ax], f"{title_of(runs)}: yaw rate", LABELS[x])
    return fig


def inputs_figure(runs: list[RunData], x: str = "t"):
    """Control inputs theta_R and beta_R of each run."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for run, color in zip(runs, colors(runs)):
        for ax, key in ((a1, "theta_R"), (a2, "beta_R")):
            if run.has(key):
                ax.plot(_x(run, x), run.series[key] * DEG, color=color, lw=1, label=run.label)
    for ax, key in ((a1, "theta_R"), (a2, "beta_R")):
        ax.set_ylabel(LABELS[key])
        if not ax.lines:
            _missing(ax, key)
    _legend(a1)
    _finish(fig, (a1, a2), f"{title_of(runs)}: control inputs", LABELS[x])
    return fig


def wheel_label(j: int) -> str:
    return f"axle {j // 2 + 1} {'left' if j % 2 == 0 else 'right'}"


def wheels_figure(run: RunData, x: str = "t"):
    """Commanded (solid) and actual (dashed) steering angle of every wheel: one panel per axle and side."""
    cmd = run.series.get("wheel_cmd")
    n_w = cmd.shape[1] if cmd is not None and np.ndim(cmd) == 2 else 0
    n_axles = max(n_w // 2, 1)
    fig, axes = plt.subplots(n_axles, 2, figsize=(11, 1.9 * n_axles + 1.2), sharex=True, sharey=True,
                             squeeze=False)
    xs = _x(run, x)
    actual = run.series.get("wheel_actual") if run.has("wheel_actual") else None
    for j in range(2 * n_axles):
        ax = axes[j // 2, j % 2]
        if j < n_w:
            ax.plot(xs, cmd[:, j] * DEG, color="C0", lw=1, label=f"{wheel_label(j)}: commanded")
            if actual is not None and actual.shape[1] > j:
                ax.plot(xs, actual[:, j] * DEG, color="C1", ls="--", lw=1, label=f"{wheel_label(j)}: actual")
            _legend(ax, loc="upper left")
        else:
            _missing(ax, "wheel angles")
        ax.grid(True, alpha=0.3)
        if j % 2 == 0:
            ax.set_ylabel(LABELS["wheel"])
    for ax in axes[-1]:
        ax.set_xlabel(LABELS[x])
    note = "" if actual is not None else " (actual angles not recorded)"
    fig.suptitle(f"{title_of([run])}: wheel steering angles, commanded vs actual{note}")
    fig.tight_layout()
    return fig


def wheel_compare_figure(runs: list[RunData], x: str = "t"):
    """Commanded angles of the wheels of the first and last axle, one panel per wheel, runs overlaid."""
    n_w = runs[0].series["wheel_cmd"].shape[1]
    cols = [0, 1, n_w - 2, n_w - 1]
    fig, axes = plt.subplots(len(cols), 1, figsize=(9, 9), sharex=True)
    for ax, j in zip(axes, cols):
        for run, color in zip(runs, colors(runs)):
            ax.plot(_x(run, x), run.series["wheel_cmd"][:, j] * DEG, color=color, lw=1, label=run.label)
        ax.set_ylabel(f"{wheel_label(j)}\n" + LABELS["wheel"], fontsize=8)
    _legend(axes[0], ncol=len(runs))
    _finish(fig, axes, f"{title_of(runs)}: commanded wheel angles", LABELS[x])
    return fig


def solver_figure(runs: list[RunData], x: str = "t"):
    """Solver time and controller step time (log scale) with the control-period line and the count of
    steps over it, and solver iterations."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    single = len(runs) == 1
    period_ms = runs[0].control_period_s * 1e3
    for run, color in zip(runs, colors(runs)):
        xs = _x(run, x)
        for key, name, style in (("step_time_s", "controller step", dict(lw=0.6, alpha=0.55)),
                                 ("solve_time_s", "solver", dict(lw=0.8))):
            if not run.has(key):
                continue
            ms = np.maximum(run.series[key] * 1e3, 1e-3)
            over = int(np.count_nonzero(ms > period_ms))
            line_color = ("C1" if key == "step_time_s" else "C0") if single else color
            a1.plot(xs, ms, color=line_color, ls="-" if single or key == "solve_time_s" else ":", **style,
                    label=f"{'' if single else run.label + ': '}{name} ({over} of {ms.size} steps > {period_ms:g} ms)")
        if run.has("iterations"):
            a2.plot(xs, run.series["iterations"], color=color if not single else "C0", lw=0.8, label=run.label)
    a1.axhline(period_ms, color="r", ls="--", lw=1.2, label=f"control period {period_ms:g} ms")
    a1.set_yscale("log")
    a1.set_ylabel(LABELS["time_ms"] + " (log scale)")
    if not a2.lines:
        _missing(a2, "iterations")
    a2.set_ylabel(LABELS["iterations"])
    _legend(a1, loc="upper right")
    _finish(fig, (a1, a2), f"{title_of(runs)}: computation time", LABELS[x])
    return fig


def speed_figure(runs: list[RunData], x: str = "t"):
    """Speed and its set-point."""
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for run, color in zip(runs, colors(runs)):
        if run.has("v"):
            ax.plot(_x(run, x), run.series["v"], color=color, lw=1, label=f"{run.label}: speed")
        if run.has("v_ref"):
            ax.plot(_x(run, x), run.series["v_ref"], color=color, ls="--", lw=0.8, label=f"{run.label}: set-point")
    ax.set_ylabel(LABELS["v"])
    _legend(ax)
    _finish(fig, [ax], f"{title_of(runs)}: speed", LABELS[x])
    return fig


def compare_figure(runs: list[RunData], x: str = "t"):
    """The paper's comparison layout: lateral error, heading error, inputs, solver time (log scale,
    control-period line), runs overlaid (semi-transparent, so a later run does not hide an earlier one)."""
    fig, axes = plt.subplots(5, 1, figsize=(9, 12), sharex=True)
    style = dict(lw=0.9, alpha=0.8 if len(runs) > 1 else 1.0)
    for run, color in zip(runs, colors(runs)):
        xs = _x(run, x)
        axes[0].plot(xs, run.series["d"], color=color, label=run.label, **style)
        axes[1].plot(xs, run.series["heading_error"] * DEG, color=color, **style)
        for ax, key in ((axes[2], "theta_R"), (axes[3], "beta_R")):
            if run.has(key):
                ax.plot(xs, run.series[key] * DEG, color=color, **style)
        if run.has("solve_time_s"):
            axes[4].plot(xs, np.maximum(run.series["solve_time_s"] * 1e3, 1e-3), color=color, **style)
    period_ms = runs[0].control_period_s * 1e3
    axes[4].axhline(period_ms, color="r", ls="--", lw=1.2, label=f"control period {period_ms:g} ms")
    axes[4].set_yscale("log")
    for ax, key, name in zip(axes, ("d", "heading_error", "theta_R", "beta_R", "time_ms"),
                             ("(a)", "(b)", "(c)", "(d)", "(e)")):
        ax.set_ylabel(LABELS[key] if key != "time_ms" else "solver time [ms] (log)", fontsize=9)
        ax.text(0.005, 0.97, name, transform=ax.transAxes, va="top", fontsize=9, fontweight="bold")
        if not ax.lines:
            _missing(ax, key)
    for ax in axes[:2]:
        ax.axhline(0.0, color="k", lw=0.5)
    axes[0].legend(fontsize=8, ncol=min(len(runs), 5), loc="upper right")
    axes[4].legend(fontsize=8, loc="upper right")
    _finish(fig, axes, f"{title_of(runs)}: comparison", LABELS[x])
    return fig


# ------------------------------------------------------------------------------------ box plots
def _boxes(ax, data: list[np.ndarray], labels: list[str], ylabel: str, title: str, log: bool = False) -> None:
    ax.boxplot(data, whis=1.5, showfliers=True,
               flierprops=dict(marker=".", markersize=3, alpha=0.5, markeredgecolor="0.3"))
    for i, values in enumerate(data, start=1):
        if len(values):
            peak = float(np.max(values))
            ax.plot(i, peak, marker="D", color="r", ms=5, ls="none")
            ax.annotate(f"{peak:.3g}", (i, peak), (6, 0), textcoords="offset points", fontsize=7, color="r",
                        va="center")
    ax.set_xticks(range(1, len(labels) + 1), labels, rotation=20 if len(labels) > 3 else 0)
    ax.set(ylabel=ylabel, title=title)
    if log:
        ax.set_yscale("log")
    ax.grid(True, axis="y", alpha=0.3)


def error_boxes_figure(runs: list[RunData]):
    """Box plots of |d| and |heading error| per run, outliers and the maximum shown, whisker rule stated."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.6))
    labels = [r.label for r in runs]
    _boxes(a1, [np.abs(r.series["d"]) for r in runs], labels, LABELS["abs_d"], "lateral error")
    _boxes(a2, [np.abs(r.series["heading_error"]) * DEG for r in runs], labels, LABELS["abs_heading_error"],
           "heading error")
    fig.suptitle(f"{title_of(runs)}: error distribution")
    fig.text(0.5, 0.005, WHISKER_RULE, ha="center", va="bottom", fontsize=7, color="0.3", wrap=True)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def solver_boxes_figure(runs: list[RunData], iterations: bool = True):
    """Box plots of solver and controller-step time (log scale, control-period line) and iterations."""
    n = 3 if iterations else 2
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.6))
    labels = [r.label for r in runs]
    period_ms = runs[0].control_period_s * 1e3
    for ax, key, name in ((axes[0], "solve_time_s", "solver time"), (axes[1], "step_time_s", "controller step")):
        data = [np.maximum(r.series[key] * 1e3, 1e-3) if r.has(key) else np.array([]) for r in runs]
        _boxes(ax, data, labels, LABELS["time_ms"], name, log=True)
        ax.axhline(period_ms, color="r", lw=0.8, ls="--", label=f"control period {period_ms:g} ms")
        ax.legend(loc="upper left", fontsize=8)
    if iterations:
        _boxes(axes[2], [r.series["iterations"] if r.has("iterations") else np.array([]) for r in runs], labels,
               LABELS["iterations"], "solver iterations")
    fig.suptitle(f"{title_of(runs)}: computation")
    fig.text(0.5, 0.005, WHISKER_RULE, ha="center", va="bottom", fontsize=7, color="0.3", wrap=True)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig
