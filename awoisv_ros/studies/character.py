"""Steering character from the trend of the steady radius R with speed (paper Sec. 3.3).

The slope dR/dv is made relative to the theoretical radius |cot theta_R|: s = (dR/dv) / R_th in
1/(m/s). |s| < NEUTRAL_SLOPE is neutral, s > 0 (R grows with v) understeer, s < 0 oversteer.
"""
from __future__ import annotations

import math

import numpy as np

NEUTRAL_SLOPE = 2e-3  # 1/(m/s): below 0.2 % change of R per m/s the vehicle counts as neutral
UNDERSTEER, NEUTRAL, OVERSTEER = "understeer", "neutral", "oversteer"


def character(slope: float) -> str:
    """Classify a relative slope s (1/(m/s))."""
    if not math.isfinite(slope):
        raise ValueError(f"slope: must be finite, got {slope}")
    if abs(slope) < NEUTRAL_SLOPE:
        return NEUTRAL
    return UNDERSTEER if slope > 0.0 else OVERSTEER


def local_slopes(speeds, radii, radius_theory: float) -> np.ndarray:
    """Per-speed relative slopes (np.gradient: central inside, one-sided at the ends)."""
    speeds = np.asarray(speeds, dtype=float)
    radii = np.asarray(radii, dtype=float)
    if speeds.size < 2 or speeds.shape != radii.shape:
        raise ValueError("local_slopes: need >= 2 speeds and one radius per speed")
    return np.gradient(radii, speeds) / radius_theory


def line_slope(speeds, radii, radius_theory: float) -> float:
    """Least-squares slope of R over all speeds of one beta_R line, relative to R_th."""
    speeds = np.asarray(speeds, dtype=float)
    radii = np.asarray(radii, dtype=float)
    if speeds.size < 2 or speeds.shape != radii.shape:
        raise ValueError("line_slope: need >= 2 speeds and one radius per speed")
    return float(np.polyfit(speeds, radii, 1)[0] / radius_theory)


def paper_rule(theta_R: float, beta_R: float) -> str:
    """The paper's finding: same sign of theta_R and beta_R -> understeer, opposite -> oversteer,
    beta_R = 0 -> neutral (beta_R = +90 deg counts as positive, as the paper's inputs do)."""
    if beta_R == 0.0 or theta_R == 0.0:
        return NEUTRAL
    return UNDERSTEER if (theta_R > 0.0) == (beta_R > 0.0) else OVERSTEER
