"""Offline closed loop: controller at the control period against the truth plant.

Per control step (50 Hz): noisy plant measurement -> Frenet state (projection with the previous
s as hint) -> reference over the horizon -> controller.step -> wheel-angle commands to the plant's
steering actuators; the speed loop follows the scenario's speed profile (or brakes to standstill
on a safe-stop command). Errors are recorded from the true state.
An optional transport delay (`transport_delay_steps` control periods: computation + bus) holds
every command in a delay line before it reaches the plant; `plant_vehicle` lets the truth plant
use other vehicle data (e.g. steering lag or rate) than the controller's vehicle file.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..control import MeasuredState, MpcConfig, make_controller
from ..frenet import Scenario
from ..frenet.horizon import horizon_speed
from ..metrics import compute_metrics
from ..progress import ScenarioProgress
from ..sim import PlantConfig, SpeedController, TruthPlant
from ..sim.plant import DEFAULT_RHS
from ..vehicle import VehicleParams

SERIES = ("t", "x", "y", "psi", "s", "d", "e_psi", "e_psi_ref", "heading_error", "beta", "r", "v",
          "v_ref", "theta_R", "beta_R", "iterations", "solve_time_s", "step_time_s")


@dataclass
class ClosedLoopResult:
    """Time series (one row per control step) and the metrics of one run."""

    controller: str
    scenario: str
    series: dict            # name -> (n,) array; wheel_cmd, wheel_actual -> (n, 2N)
    statuses: list
    metrics: dict

    def to_csv(self, path) -> None:
        n_w = self.series["wheel_cmd"].shape[1]
        cols = [self.series[k] for k in SERIES]
        cols += [self.series["wheel_cmd"][:, j] for j in range(n_w)]
        cols += [self.series["wheel_actual"][:, j] for j in range(n_w)]
        header = list(SERIES) + [f"delta_cmd_{j}" for j in range(n_w)] + \
            [f"delta_act_{j}" for j in range(n_w)] + ["status"]
        with open(path, "w") as fh:
            fh.write(",".join(header) + "\n")
            for i in range(len(self.statuses)):
                fh.write(",".join(f"{c[i]:.6g}" for c in cols) + f",{self.statuses[i]}\n")


def simulate(scenario: Scenario, controller: str = "ft-ltvmpc", vehicle: VehicleParams | None = None,
             mpc_config: MpcConfig | None = None, plant_config: PlantConfig | None = None,
             duration: float | None = None, progress: bool | None = True,
             plant_rhs: str = DEFAULT_RHS, plant_vehicle: VehicleParams | None = None,
             transport_delay_steps: int = 0) -> ClosedLoopResult:
    """Run `controller` on `scenario` against the truth plant until the scenario ends (or
    `duration` s). Deterministic for a given plant seed. progress: scenario-time bar on stderr
    (True: always, None: only on a terminal, False: off). plant_rhs: the plant's right-hand side,
    "numba" (compiled, default) or "python" (the reference implementation). The controller uses
    `vehicle`, the plant `plant_vehicle` (default: the same); each command reaches the plant
    `transport_delay_steps` control periods after it was computed (0: in the same period)."""
    vehicle = vehicle or VehicleParams.default()
    cfg = mpc_config or MpcConfig.from_yaml()
    if isinstance(transport_delay_steps, bool) or int(transport_delay_steps) != transport_delay_steps \
            or transport_delay_steps < 0:
        raise ValueError(f"transport_delay_steps: must be an integer >= 0, got {transport_delay_steps!r}")
    ctrl = make_controller(controller, vehicle, cfg)
    plant = TruthPlant(plant_vehicle or vehicle, plant_config or PlantConfig.from_yaml(), rhs=plant_rhs)
    speed_loop = SpeedController(vehicle)
    path, profile = scenario.path, scenario.speed_profile
    x0, y0, psi0 = scenario.initial_pose()
    v0 = scenario.initial.v
    plant.reset(x=x0, y=y0, psi=psi0, vx=v0)
    dt, t_mpc, n = cfg.control_period, cfg.mpc_period, cfg.horizon
    t_end = scenario.max_time if duration is None else min(duration, scenario.max_time)
    steps = int(math.ceil(t_end / dt))
    rows = {k: [] for k in SERIES}
    wheel_cmd, wheel_act, statuses = [], [], []
    s_meas = s_true = scenario.initial.s
    # commands sent but not yet applied, oldest first: the plant holds its initial wheel angles
    in_transit = deque([(np.asarray(plant.state.delta, dtype=float), np.zeros(vehicle.n_wheels))]
                       * int(transport_delay_steps))
    expected = steps * dt if duration is not None else min(scenario.nominal_duration, steps * dt)
    bar = ScenarioProgress(expected, f"{scenario.name}/{controller}", progress, limit_s=steps * dt)
    ended = f"duration {duration:g} s reached" if duration is not None and duration < scenario.max_time \
        else "scenario time limit reached"
    true = plant.state
    for _ in range(steps):
        s_true, d_true, e_true = path.frenet_state(true.x, true.y, true.psi, s_true)
        if scenario.finished(s_true, true.t):
            ended = "end of path reached" if s_true >= scenario.stop_s else "scenario time limit reached"
            break
        meas = plant.measure()
        s_meas, d_meas, e_meas = path.frenet_state(meas.x, meas.y, meas.psi, s_meas)
        v_meas = meas.v
        ref = path.horizon(s_meas, horizon_speed(v_meas), t_mpc, n)
        cmd = ctrl.step(MeasuredState(s_meas, d_meas, e_meas, meas.beta, meas.r, v_meas), ref)
        if cmd.safe_stop:
            v_ref, a_ref = 0.0, 0.0
        else:
            v_ref, a_ref = float(profile.command(s_meas)), float(profile.acceleration(s_meas))
        torque = speed_loop.torques(v_ref, a_ref, meas, dt, beta_ref=cmd.beta_R)
        e_ref_true = float(path.e_psi_ref_at(s_true))
        for key, value in (("t", true.t), ("x", true.x), ("y", true.y), ("psi", true.psi),
                           ("s", s_true), ("d", d_true), ("e_psi", e_true), ("e_psi_ref", e_ref_true),
                           ("heading_error", math.remainder(e_true - e_ref_true, 2 * math.pi)),
                           ("beta", true.beta), ("r", true.r), ("v", true.v), ("v_ref", v_ref),
                           ("theta_R", cmd.theta_R), ("beta_R", cmd.beta_R),
                           ("iterations", cmd.iterations), ("solve_time_s", cmd.solve_time_s),
                           ("step_time_s", cmd.step_time_s)):
            rows[key].append(value)
        wheel_cmd.append(cmd.wheel_angles)
        wheel_act.append(np.asarray(true.delta))
        statuses.append(cmd.status.value)
        in_transit.append((cmd.wheel_angles, torque))
        true = plant.step(*in_transit.popleft(), dt)
        bar.update(true.t)
    bar.finish(ended)
    series = {k: np.asarray(v, dtype=float) for k, v in rows.items()}
    series["wheel_cmd"] = np.asarray(wheel_cmd)
    series["wheel_actual"] = np.asarray(wheel_act)
    metrics = compute_metrics(series["d"], series["heading_error"], series["wheel_cmd"],
                              series["solve_time_s"], series["iterations"], statuses,
                              heading_reference_rad=series["e_psi_ref"], times_s=series["t"])
    metrics.update(controller=controller, scenario=scenario.name, speed_mps=scenario.speed,
                   duration_s=float(series["t"][-1]) if series["t"].size else 0.0,
                   step_time_median_ms=float(np.median(series["step_time_s"]) * 1e3),
                   step_time_p99_ms=float(np.percentile(series["step_time_s"], 99) * 1e3),
                   step_time_max_ms=float(np.max(series["step_time_s"]) * 1e3),
                   completed=bool(scenario.finished(s_true, plant.state.t) or duration is not None))
    return ClosedLoopResult(controller, scenario.name, series, statuses, metrics)
