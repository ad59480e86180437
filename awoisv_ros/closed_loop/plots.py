"""Figures of closed-loop runs (matplotlib, Agg): one run (awoisv-sim) and run comparisons (awoisv-cases).

The figures are awoisv_ros.plotting's (one style with the bag report and awoisv-compare); this
module turns ClosedLoopResult objects into plotting.RunData and writes the PNG files. Every
function writes one PNG and returns its path (plot_run: the list of them).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import plotting
from ..plotting import DEG, PATH_SAMPLES, RunData, save

RUN_FIGURES = ("path", "heading", "errors", "beta_r", "inputs", "wheels", "solver", "speed", "error_boxes")


def run_data(result, path=None, label: str = "", control_period_s: float = plotting.CONTROL_PERIOD_S) -> RunData:
    """RunData of a ClosedLoopResult; `path` is the scenario's ReferencePath (motion modes, reference)."""
    return RunData(result.series, scenario=result.scenario, controller=result.controller, label=label, path=path,
                   control_period_s=control_period_s)


def _runs(results: dict, path=None) -> list[RunData]:
    """label -> ClosedLoopResult as RunData (labels kept for the legends)."""
    return [run_data(res, path, label) for label, res in results.items()]


# ------------------------------------------------------------------------------------ one run
def plot_run(result, path, out_dir, control_period_s: float = plotting.CONTROL_PERIOD_S) -> list[Path]:
    """The figures of one run (RUN_FIGURES) in out_dir; `path` is the scenario's ReferencePath."""
    out_dir = Path(out_dir)
    run = [run_data(result, path, control_period_s=control_period_s)]
    builders = {"path": lambda: plotting.trajectory_figure(run), "heading": lambda: plotting.heading_figure(run),
                "errors": lambda: plotting.errors_figure(run), "beta_r": lambda: plotting.sideslip_yaw_figure(run),
                "inputs": lambda: plotting.inputs_figure(run), "wheels": lambda: plotting.wheels_figure(run[0]),
                "solver": lambda: plotting.solver_figure(run), "speed": lambda: plotting.speed_figure(run),
                "error_boxes": lambda: plotting.error_boxes_figure(run)}
    return [save(builders[name](), out_dir / f"{name}.png") for name in RUN_FIGURES]


# ------------------------------------------------------------------------------------ comparisons
def plot_reference(path, file, scenario: str = "") -> Path:
    """Reference path (x-y) with its motion-mode segments, curvature and reference relative heading
    along s (Fig. 9a/11a)."""
    plt = plotting.plt
    s = np.linspace(0.0, path.length, PATH_SAMPLES)
    xy = path.position(s)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7.5), gridspec_kw={"height_ratios": [3, 2]})
    a1.plot(xy[:, 0], xy[:, 1], "k", lw=1)
    a1.plot(*xy[0], "go", ms=7, label="start")
    a1.plot(*xy[-1], "rs", ms=7, label="end")
    plotting.label_motion_modes(a1, path)
    a1.set(xlabel=plotting.LABELS["x"], ylabel=plotting.LABELS["y"], aspect="equal",
           title=f"{scenario or 'scenario'}: reference path (motion modes of Table 1)")
    a1.legend(fontsize=8)
    a1.grid(True, alpha=0.3)
    a2.plot(s, path.curvature(s), "C0", label=r"curvature $\kappa$")
    a2.set(xlabel=plotting.LABELS["s"], ylabel=r"curvature $\kappa$ [1/m]")
    twin = a2.twinx()
    twin.plot(s, path.e_psi_ref_at(s) * DEG, "C1", label=r"$e_{\psi,ref}$")
    twin.set_ylabel(r"reference relative heading $e_{\psi,ref}$ [deg]")
    for s0, _, _ in plotting.motion_mode_spans(path)[1:]:
        a2.axvline(s0, color="0.6", lw=0.6, ls=":")
    a2.legend(handles=a2.get_lines()[:1] + twin.get_lines(), loc="upper right", fontsize=8)
    a2.grid(True, alpha=0.3)
    fig.tight_layout()
    return save(fig, file)


def plot_paths(results: dict, path, file) -> Path:
    """Reference path and each run's CG path; results: label -> ClosedLoopResult."""
    return save(plotting.trajectory_figure(_runs(results, path)), file)


def plot_heading_tracking(results: dict, file, x: str = "t") -> Path:
    """Reference and tracked relative heading of each run against x ('t' or 's')."""
    return save(plotting.heading_figure(_runs(results), x), file)


def plot_error_curves(results: dict, file, x: str = "t") -> Path:
    """Lateral and heading error of each run against x."""
    return save(plotting.errors_figure(_runs(results), x), file)


def plot_beta_r(results: dict, file, x: str = "t") -> Path:
    """Sideslip (with the commanded beta_R dashed) and yaw rate of each run against x."""
    return save(plotting.sideslip_yaw_figure(_runs(results), x), file)


def plot_yaw_rate(results: dict, file, x: str = "t") -> Path:
    """Yaw rate of each run against x (Fig. 11f)."""
    return save(plotting.yaw_rate_figure(_runs(results), x), file)


def plot_inputs(results: dict, file, x: str = "t") -> Path:
    """Control inputs theta_R, beta_R of each run against x."""
    return save(plotting.inputs_figure(_runs(results), x), file)


def plot_wheel_angles(results: dict, file, x: str = "t") -> Path:
    """Commanded wheel angles of the first and last axle of each run (Fig. 11g)."""
    return save(plotting.wheel_compare_figure(_runs(results), x), file)


def plot_error_boxes(results: dict, file) -> Path:
    """Box plots of |lateral error| and |heading error| per run (Fig. 11d-e)."""
    return save(plotting.error_boxes_figure(_runs(results)), file)


def plot_solver_boxes(results: dict, file, iterations: bool = True) -> Path:
    """Box plots of solver time and controller step time (log scale) and, optionally, iterations."""
    return save(plotting.solver_boxes_figure(_runs(results), iterations), file)
