"""Longitudinal speed loop for the truth plant: speed reference -> per-wheel drive/brake torques.

PI on the signed speed along a drive direction, with feed-forward of the acceleration reference
and a standstill hold. Allocation (docs/plant.md): the total force F = m (a_ref + PI) along the
CG velocity direction beta_d is shared between the wheels in proportion to their static load and
each share is projected onto the wheel's rolling direction: T_i = R_eff F (Fz_i / m g) cos(delta_i
- beta_d), clamped to +-max_wheel_torque. Uses only the nominal VehicleParams.
"""
from __future__ import annotations

import math

import numpy as np

from ..dynamics import kinematic_motion
from ..vehicle import GRAVITY, VehicleParams
from .plant import PlantState


class SpeedRamp:
    """The ECU's speed set-point: it moves toward the commanded speed (m/s) by at most
    accel_limit * duration per step; while the ramp limits, its slope is the feed-forward
    acceleration (m/s^2), 0 otherwise. A safe stop ramps to 0."""

    def __init__(self, v0: float = 0.0) -> None:
        self.v_set = float(v0)

    def step(self, target: float, accel_limit: float, duration: float) -> tuple[float, float]:
        """(set-point m/s, feed-forward acceleration m/s^2) after `duration` s toward `target`."""
        step = accel_limit * duration
        change = target - self.v_set
        a_ff = 0.0
        if abs(change) > step:
            change = math.copysign(step, change)
            a_ff = change / duration
        self.v_set += change
        return self.v_set, a_ff


class SpeedController:
    """Speed PI with standstill hold.

    kp (1/s) and ki (1/s^2) act on the speed error in m/s and give an acceleration command.
    Hold: when |v_ref| < stop_speed (m/s), |a_ref| < stop_accel (m/s^2) and the speed is below
    hold_speed (m/s), the wheels are braked with T_i = -hold_damping dz(omega_i) (N m s/rad),
    dz a dead zone of hold_deadband (rad/s, a few wheel-speed noise sigmas) so that measurement
    noise does not jiggle a vehicle at rest; the integrator is reset. This brings the vehicle to
    rest and keeps it there without creep (the signed torque interface has no separate brake).
    Braking never pushes through zero speed: a deceleration opposing the motion is limited to
    |v| / dt unless v_ref lies on the other side of zero (then the vehicle reverses).
    direction_speed (m/s): below it the drive direction comes from the wheel angles
    (kinematic sideslip) rather than from the measured velocity.
    """

    def __init__(self, vehicle: VehicleParams, kp: float = 4.0, ki: float = 4.0,
                 stop_speed: float = 0.02, stop_accel: float = 0.05, hold_speed: float = 0.3,
                 hold_damping: float | None = None, hold_deadband: float = 0.15,
                 direction_speed: float = 0.3) -> None:
        if not isinstance(vehicle, VehicleParams):
            raise ValueError("vehicle: must be a VehicleParams")
        if hold_damping is None:  # vehicle decelerates with a 0.3 s time constant
            hold_damping = vehicle.mass * vehicle.wheel_radius**2 / (vehicle.n_wheels * 0.3)
        for name, value in (("kp", kp), ("ki", ki), ("stop_speed", stop_speed),
                            ("stop_accel", stop_accel), ("hold_speed", hold_speed),
                            ("hold_damping", hold_damping), ("hold_deadband", hold_deadband),
                            ("direction_speed", direction_speed)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: must be finite and non-negative, got {value}")
        self.vehicle = vehicle
        self.kp, self.ki = float(kp), float(ki)
        self.stop_speed, self.stop_accel = float(stop_speed), float(stop_accel)
        self.hold_speed, self.hold_damping = float(hold_speed), float(hold_damping)
        self.hold_deadband = float(hold_deadband)
        self.direction_speed = float(direction_speed)
        self._share = vehicle.static_wheel_loads / (vehicle.mass * GRAVITY)
        self._max_force = vehicle.n_wheels * vehicle.max_wheel_torque / vehicle.wheel_radius
        self.integral = 0.0  # m/s^2, integral action
        self.holding = False

    def reset(self) -> None:
        self.integral = 0.0
        self.holding = False

    def drive_direction(self, state: PlantState, beta_ref: float | None = None) -> float:
        """Body-frame direction beta_d (rad) the speed is measured and driven along."""
        if beta_ref is not None:
            return float(beta_ref)
        if state.speed > self.direction_speed:
            return state.beta
        return kinematic_motion(np.asarray(state.delta), self.vehicle.wheel_positions)[0]

    def signed_speed(self, state: PlantState, beta_d: float) -> float:
        """Speed in m/s, negative when the CG moves against the direction beta_d."""
        along = state.vx * math.cos(beta_d) + state.vy * math.sin(beta_d)
        return math.copysign(state.speed, along) if along != 0.0 else 0.0

    def torques(self, v_ref: float, a_ref: float, state: PlantState, dt: float,
                beta_ref: float | None = None) -> np.ndarray:
        """(2N,) wheel torques in N m for speed v_ref (m/s) and acceleration a_ref (m/s^2).

        state: measured PlantState; dt: control period in s; beta_ref (rad, optional): the
        intended velocity direction in the body frame (e.g. the commanded beta_R), which keeps
        the speed sign well defined near beta = +-90 deg.
        """
        for name, value in (("v_ref", v_ref), ("a_ref", a_ref), ("dt", dt)):
            if not math.isfinite(value):
                raise ValueError(f"{name}: must be finite, got {value}")
        if dt <= 0.0:
            raise ValueError(f"dt: must be positive, got {dt}")
        if beta_ref is not None and not math.isfinite(beta_ref):
            raise ValueError(f"beta_ref: must be finite, got {beta_ref}")
        vehicle = self.vehicle
        omega = np.asarray(state.omega, dtype=float)
        beta_d = self.drive_direction(state, beta_ref)
        speed = self.signed_speed(state, beta_d)
        self.holding = (abs(v_ref) < self.stop_speed and abs(a_ref) < self.stop_accel
                        and abs(speed) < self.hold_speed)
        if self.holding:
            self.integral = 0.0
            excess = np.sign(omega) * np.maximum(np.abs(omega) - self.hold_deadband, 0.0)
            torque = -self.hold_damping * excess
            return np.clip(torque, -vehicle.max_wheel_torque, vehicle.max_wheel_torque)
        error = v_ref - speed
        accel = a_ref + self.kp * error + self.integral
        # Braking stops at zero speed: a brake cannot reverse the vehicle unless v_ref asks for it.
        motion = math.copysign(1.0, speed) if abs(speed) > 1e-3 else math.copysign(1.0, v_ref)
        if accel * motion < 0.0 and v_ref * motion >= 0.0:
            accel = math.copysign(min(abs(accel), abs(speed) / dt), accel)
        force = vehicle.mass * accel
        saturated = abs(force) >= self._max_force and math.copysign(1.0, error) == math.copysign(1.0, force)
        if not saturated:
            self.integral += self.ki * error * dt
        projection = np.cos(np.asarray(state.delta, dtype=float) - beta_d)
        torque = vehicle.wheel_radius * force * self._share * projection
        return np.clip(torque, -vehicle.max_wheel_torque, vehicle.max_wheel_torque)
