"""Figure-eight model check (paper Sec. 3.3, Fig. 5): v-beta-r model against the truth plant.

Inputs: v = 15 m/s, |cot theta_R| = 40 m, beta_R = 30 deg; a left circle (theta_R > 0) then a
right circle (theta_R < 0), each lasting `loops` x 2 pi 40 m / 15 m/s, wheel angles from
kinematics.wheel_angles. With beta_R fixed at +30 deg the right circle has opposite signs of
theta_R and beta_R (the oversteering combination); `mirrored=True` flips beta_R to -30 deg with
theta_R so the second circle is the mirror image of the first. The model holds v constant; the
plant runs its speed controller with v_ref = 15 m/s along beta_R and its measurement noise off.
Both start from the kinematic state (beta = beta_R, r = v tan theta_R) at the origin, heading along +x.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..dynamics import vbr_rhs
from ..kinematics import wheel_angles
from ..sim import PlantConfig, SpeedController, TruthPlant
from ..vehicle import VehicleParams
from .steady_state import CONTROL_PERIOD

SPEED = 15.0                   # m/s
RADIUS = 40.0                  # m, theoretical |cot theta_R|
BETA_R = math.radians(30.0)    # rad
THETA_R = math.atan(1.0 / RADIUS)  # rad, left circle; the right circle uses -THETA_R


@dataclass(frozen=True)
class FigureEightResult:
    """Time series on the common grid t (s) and RMS / max differences plant - model."""

    t: np.ndarray
    theta_R: np.ndarray  # rad, input on the grid
    beta_R: np.ndarray   # rad, input on the grid
    target: dict      # x, y (m): kinematic path of the inputs (no slip)
    model: dict       # x, y (m), psi, beta (rad), r (rad/s)
    plant: dict       # x, y, psi, beta, r, speed (m/s)
    metrics: dict     # duration_s, plant speed range, per "all", "circle_1", "circle_2": differences


def _segments(loops: float, mirrored: bool):
    """Circle duration (s) and [(t0, t1, theta_R, beta_R)] of the two circles."""
    periods = max(1, round(loops * 2.0 * math.pi * RADIUS / SPEED / CONTROL_PERIOD))
    duration = periods * CONTROL_PERIOD  # whole control periods: model and plant switch together
    beta_2 = -BETA_R if mirrored else BETA_R
    return duration, [(0.0, duration, THETA_R, BETA_R), (duration, 2.0 * duration, -THETA_R, beta_2)]


def _integrate(rhs_for, z0, segments, grid):
    """Piecewise-constant-input integration on the sample grid; returns (len(grid), len(z0))."""
    out = np.empty((grid.size, len(z0)))
    z = np.asarray(z0, dtype=float)
    for t0, t1, theta, beta in segments:
        mask = (grid >= t0 - 1e-12) & (grid <= t1 + 1e-12)
        sol = solve_ivp(rhs_for(theta, beta), (t0, t1), z, t_eval=grid[mask], method="LSODA",
                        rtol=1e-9, atol=1e-10)
        if sol.status != 0:
            raise RuntimeError(f"figure-eight integration failed: {sol.message}")
        out[mask] = sol.y.T
        z = sol.y[:, -1]
    return out


def _rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def _differences(target, model, plant, mask) -> dict:
    """RMS / max differences plant - model on the samples in mask (deg, rad/s, m)."""
    gap = np.hypot(plant["x"] - model["x"], plant["y"] - model["y"])[mask]
    return {
        "rms_beta_deg": _rms(np.degrees(plant["beta"] - model["beta"])[mask]),
        "rms_yaw_rate_rad_s": _rms((plant["r"] - model["r"])[mask]),
        "rms_position_m": _rms(gap),
        "max_position_m": float(gap.max()),
        "end_position_m": float(gap[-1]),
        "rms_position_model_vs_target_m": _rms(np.hypot(model["x"] - target["x"],
                                                        model["y"] - target["y"])[mask]),
        "rms_position_plant_vs_target_m": _rms(np.hypot(plant["x"] - target["x"],
                                                        plant["y"] - target["y"])[mask]),
        "model_max_abs_beta_deg": float(np.degrees(np.abs(model["beta"][mask])).max()),
        "plant_max_abs_beta_deg": float(np.degrees(np.abs(plant["beta"][mask])).max()),
    }


def run_figure_eight(vehicle: VehicleParams, config: PlantConfig, loops: float = 1.0,
                     mirrored: bool = False, progress=None) -> FigureEightResult:
    """Run the check; `loops` scales the length of each circle (1 = one full theoretical loop)."""
    if not (math.isfinite(loops) and loops > 0.0):
        raise ValueError(f"loops: must be positive, got {loops}")
    pos = vehicle.wheel_positions
    duration, segments = _segments(loops, mirrored)
    steps = figure_eight_steps(loops)
    grid = np.arange(steps + 1) * CONTROL_PERIOD
    second = grid >= duration - 1e-9
    theta = np.where(second, -THETA_R, THETA_R)
    beta_in = np.where(second, segments[1][3], BETA_R)

    def model_rhs(theta_R, beta_R):
        delta = wheel_angles(theta_R, beta_R, pos)

        def rhs(_t, z):
            beta, r, _x, _y, psi = z
            d_beta, d_r = vbr_rhs([SPEED, beta, r], delta, vehicle)[1:]
            return [d_beta, d_r, SPEED * math.cos(psi + beta), SPEED * math.sin(psi + beta), r]
        return rhs

    def target_rhs(theta_R, beta_R):
        def rhs(_t, z):
            return [SPEED * math.cos(z[2] + beta_R), SPEED * math.sin(z[2] + beta_R),
                    SPEED * math.tan(theta_R)]
        return rhs

    r0 = SPEED * math.tan(THETA_R)
    m = _integrate(model_rhs, [BETA_R, r0, 0.0, 0.0, 0.0], segments, grid)
    k = _integrate(target_rhs, [0.0, 0.0, 0.0], segments, grid)
    model = {"x": m[:, 2], "y": m[:, 3], "psi": m[:, 4], "beta": m[:, 0], "r": m[:, 1]}
    target = {"x": k[:, 0], "y": k[:, 1]}

    plant_cfg = config.with_changes(measurement_noise=False)
    plant = TruthPlant(vehicle, plant_cfg)
    controller = SpeedController(vehicle)
    state = plant.reset(vx=SPEED * math.cos(BETA_R), vy=SPEED * math.sin(BETA_R), r=r0,
                        delta=wheel_angles(THETA_R, BETA_R, pos))
    rows = [state]
    for i in range(steps):
        delta = wheel_angles(theta[i], beta_in[i], pos, previous=state.delta)
        torque = controller.torques(SPEED, 0.0, plant.measure(), CONTROL_PERIOD,
                                    beta_ref=float(beta_in[i]))
        state = plant.step(delta, torque, grid[i + 1] - grid[i])
        rows.append(state)
        if progress is not None:
            progress.update(1)
    plant_out = {
        "x": np.array([s.x for s in rows]), "y": np.array([s.y for s in rows]),
        "psi": np.array([s.psi for s in rows]),
        "beta": np.unwrap(np.array([math.atan2(s.vy, s.vx) for s in rows])),
        "r": np.array([s.r for s in rows]), "speed": np.array([s.speed for s in rows]),
    }
    metrics = {"duration_s": float(grid[-1]),
               "all": _differences(target, model, plant_out, np.ones(grid.size, bool)),
               "circle_1": _differences(target, model, plant_out, ~second),
               "circle_2": _differences(target, model, plant_out, second),
               "plant_speed_min_m_s": float(plant_out["speed"].min()),
               "plant_speed_max_m_s": float(plant_out["speed"].max())}
    return FigureEightResult(grid, theta, beta_in, target, model, plant_out, metrics)


def figure_eight_steps(loops: float) -> int:
    """Number of control periods of a run (for progress bars)."""
    return int(round(2.0 * _segments(loops, False)[0] / CONTROL_PERIOD))
