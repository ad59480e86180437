"""Steady-state cornering of the v-beta-r model and the truth plant (paper Sec. 3.3, Fig. 6).

A case holds fixed inputs (theta_R, beta_R) and a target speed v and runs to steady state; it
reports the steady radius R = speed / r (m, CG distance to the ICR) and sideslip beta (rad).
The model keeps v constant (as the MPC's prediction model does) and stops when |dbeta/dt| and
|dr/dt| are small; the plant runs with its speed controller and stops when R, beta and the speed
have stopped changing (see is_steady).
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

CONTROL_PERIOD = 0.02   # s, speed loop and command update period of the plant runs (50 Hz)
MODEL_TOLERANCE = 1e-7  # rad/s and rad/s^2: model steady when |dbeta/dt|, |dr/dt| fall below
PLANT_WINDOW = 0.5      # s, window over which the plant's R, beta and speed must be constant
PLANT_R_TOLERANCE = 1e-4      # -, relative spread of R over the window
PLANT_BETA_TOLERANCE = 1e-4   # rad, spread of beta over the window
PLANT_SPEED_TOLERANCE = 2e-3  # -, relative speed error


@dataclass(frozen=True)
class Sweep:
    """One of the paper's sweeps: fixed theta_R (rad), beta_R values (deg) x target speeds (m/s)."""

    name: str
    theta_R: float
    beta_R_deg: tuple[float, ...]
    speeds: tuple[float, ...]

    @property
    def radius(self) -> float:
        """Theoretical radius |cot theta_R| in m."""
        return abs(1.0 / math.tan(self.theta_R))


LOSM_SWEEP = Sweep("LoSM", math.atan(1.0 / 15.0), (0.0, -30.0, -60.0, 30.0, 60.0),
                   (1.0, 2.0, 3.0, 4.0, 5.0))
LASM_SWEEP = Sweep("LaSM", math.atan(1.0 / 10.0), (80.0, 85.0, 90.0, -85.0, -80.0),
                   (1.0, 2.0, 3.0, 4.0, 5.0))


@dataclass(frozen=True)
class SteadyState:
    """Result of one case. beta is continuous around beta_R (within +-90 deg of it)."""

    sweep: str
    model: str          # 'vbr' or 'plant'
    theta_R: float      # rad
    beta_R: float       # rad
    v_target: float     # m/s
    speed: float        # m/s, steady |v|
    beta: float         # rad
    r: float            # rad/s
    converged: bool
    settle_time: float  # s, simulated time until steady (or the cap)

    @property
    def radius(self) -> float:
        """Steady R = speed / r in m (inf when r = 0)."""
        return self.speed / self.r if self.r != 0.0 else math.inf


def _near(angle: float, reference: float) -> float:
    """angle shifted by multiples of pi into (reference - pi/2, reference + pi/2]."""
    return angle - math.pi * math.floor((angle - reference + 0.5 * math.pi) / math.pi)


def model_steady_state(vehicle: VehicleParams, theta_R: float, beta_R: float, v: float,
                       t_max: float = 60.0, sweep: str = "") -> SteadyState:
    """Integrate the v-beta-r model (v held constant, Fx = 0) from the kinematic state
    beta = beta_R, r = v tan(theta_R) until |dbeta/dt|, |dr/dt| < MODEL_TOLERANCE."""
    delta = wheel_angles(theta_R, beta_R, vehicle.wheel_positions)

    def rhs(_t, z):
        return vbr_rhs([v, z[0], z[1]], delta, vehicle)[1:]

    def settled(_t, z):
        return float(np.max(np.abs(rhs(0.0, z)))) - MODEL_TOLERANCE

    settled.terminal = True
    settled.direction = -1.0
    z0 = [beta_R, v * math.tan(theta_R)]
    sol = solve_ivp(rhs, (0.0, t_max), z0, method="LSODA", events=settled, rtol=1e-10, atol=1e-12)
    if sol.status < 0:
        raise RuntimeError(f"model_steady_state: integration failed: {sol.message}")
    beta, r = sol.y[:, -1]
    converged = bool(sol.status == 1 or np.max(np.abs(rhs(0.0, sol.y[:, -1]))) < MODEL_TOLERANCE)
    return SteadyState(sweep, "vbr", theta_R, beta_R, v, abs(v), float(beta), float(r), converged,
                       float(sol.t[-1]))


def is_steady(radius: np.ndarray, beta: np.ndarray, speed: float, v_target: float) -> bool:
    """Plant steadiness over a window of samples of R (m) and beta (rad) and the last speed (m/s)."""
    spread_r = (radius.max() - radius.min()) / abs(radius[-1])
    spread_b = beta.max() - beta.min()
    return (spread_r < PLANT_R_TOLERANCE and spread_b < PLANT_BETA_TOLERANCE
            and abs(speed - v_target) < PLANT_SPEED_TOLERANCE * abs(v_target))


def plant_steady_state(vehicle: VehicleParams, config: PlantConfig, theta_R: float, beta_R: float,
                       v: float, t_max: float = 30.0, start: tuple[float, float] | None = None,
                       sweep: str = "") -> SteadyState:
    """Run the truth plant (measurement noise off) with its speed controller (v_ref = v, drive
    direction beta_R) at the commanded wheel angles until is_steady, at most t_max s.
    start: initial (beta, r) in (rad, rad/s), e.g. the model's steady state (default: the
    kinematic beta_R, v tan(theta_R))."""
    delta = wheel_angles(theta_R, beta_R, vehicle.wheel_positions)
    beta0, r0 = (beta_R, v * math.tan(theta_R)) if start is None else start
    plant = TruthPlant(vehicle, config.with_changes(measurement_noise=False))
    controller = SpeedController(vehicle)
    plant.reset(vx=v * math.cos(beta0), vy=v * math.sin(beta0), r=r0, delta=delta)
    per_sample = 5  # control periods per steadiness sample (0.1 s)
    window = int(round(PLANT_WINDOW / (per_sample * CONTROL_PERIOD))) + 1
    radii, betas = [], []
    state = plant.state
    converged = False
    while state.t < t_max - 1e-9:
        for _ in range(per_sample):
            torque = controller.torques(v, 0.0, plant.measure(), CONTROL_PERIOD, beta_ref=beta_R)
            state = plant.step(delta, torque, CONTROL_PERIOD)
        radii.append(state.speed / state.r if state.r != 0.0 else math.inf)
        betas.append(_near(math.atan2(state.vy, state.vx), beta_R))
        if len(radii) >= window and np.all(np.isfinite(radii[-window:])):
            if is_steady(np.array(radii[-window:]), np.array(betas[-window:]), state.speed, v):
                converged = True
                break
    return SteadyState(sweep, "plant", theta_R, beta_R, v, state.speed, betas[-1], state.r,
                       converged, state.t)


def run_sweep(vehicle: VehicleParams, config: PlantConfig, sweep: Sweep, progress=None,
              plant_t_max: float = 30.0) -> list[SteadyState]:
    """All cases of a sweep for both models; `progress` (e.g. a tqdm bar) is updated per case."""
    results = []
    for beta_deg in sweep.beta_R_deg:
        beta_R = math.radians(beta_deg)
        for v in sweep.speeds:
            model = model_steady_state(vehicle, sweep.theta_R, beta_R, v, sweep=sweep.name)
            plant = plant_steady_state(vehicle, config, sweep.theta_R, beta_R, v, t_max=plant_t_max,
                                       start=(model.beta, model.r), sweep=sweep.name)
            results.extend([model, plant])
            if progress is not None:
                progress.update(1)
    return results
