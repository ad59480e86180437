"""Truth plant: a planar multi-axle AWOISV with effects the controller's model leaves out.

Frames: global x, y (m) and yaw psi (rad, CCW); body frame at the CG, x forward, y left; wheel
order axle 1 left, axle 1 right, axle 2 left, ... (2N wheels). Besides the rigid-body states the
plant integrates per-wheel spin, actual steering angle, transient tire slips (relaxation lengths)
and lagged accelerations for the load transfer, all with fixed-step RK4 at PlantConfig.dt.
Equations and the differences from awoisv_ros.dynamics are in docs/plant.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .. import tire as fiala
from ..vehicle import GRAVITY, VehicleParams
from . import magic_formula as mf
from .config import PlantConfig

_BODY = 6  # x, y, psi, vx, vy, r
RHS_IMPLEMENTATIONS = ("numba", "python")  # compiled kernel (sim/fast_rhs.py), Python reference
DEFAULT_RHS = "numba"


def _frozen(values: ArrayLike) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class PlantState:
    """Plant state (or a noisy measurement of it) at time t (s); compare with as_array().

    x, y in m and psi in rad (unwrapped) in the global frame; vx, vy in m/s and r in rad/s in
    the body frame; omega (2N,) wheel spin in rad/s; delta (2N,) actual wheel steering angles in
    rad; delta_rate (2N,) their rate in rad/s.
    """

    t: float
    x: float
    y: float
    psi: float
    vx: float
    vy: float
    r: float
    omega: np.ndarray
    delta: np.ndarray
    delta_rate: np.ndarray

    def as_array(self) -> np.ndarray:
        """[t, x, y, psi, vx, vy, r, omega..., delta..., delta_rate...] as one float array."""
        return np.concatenate([[self.t, self.x, self.y, self.psi, self.vx, self.vy, self.r],
                               self.omega, self.delta, self.delta_rate])

    @property
    def speed(self) -> float:
        """|velocity of the CG| in m/s."""
        return math.hypot(self.vx, self.vy)

    @property
    def beta(self) -> float:
        """Sideslip in rad, in (-pi/2, pi/2]: velocity = v (cos beta, sin beta) in the body frame."""
        if self.vx != 0.0:
            return math.atan(self.vy / self.vx)
        return math.pi / 2 if self.vy != 0.0 else 0.0

    @property
    def v(self) -> float:
        """Signed speed in m/s: +speed when vx > 0 (or vx = 0 and vy > 0), -speed otherwise."""
        if self.vx != 0.0:
            return math.copysign(self.speed, self.vx)
        return self.vy


class TireForces(NamedTuple):
    """Per-wheel tire diagnostics (tire frame): forces in N, slips dimensionless / rad."""

    fx: np.ndarray
    fy: np.ndarray
    fz: np.ndarray
    slip_ratio: np.ndarray
    slip_angle: np.ndarray


class TruthPlant:
    """Truth plant for `vehicle` (the nominal parameters the controller also uses) and `config`.

    The plant's own parameters are the nominal ones times the config's scale factors
    (`true_vehicle`). Commands: per-wheel steering angle commands (rad) and wheel torques (N m,
    positive drives the wheel forward), held constant over a `step`. `rhs` selects the
    integrator's right-hand side: "numba" (compiled, sim/fast_rhs.py, the default) or "python"
    (the reference, `_rhs`); both integrate the same equations (agreement to 1e-9 is tested).
    """

    def __init__(self, vehicle: VehicleParams, config: PlantConfig | None = None,
                 rhs: str = DEFAULT_RHS) -> None:
        if not isinstance(vehicle, VehicleParams):
            raise ValueError("vehicle: must be a VehicleParams")
        config = PlantConfig.default() if config is None else config
        if not isinstance(config, PlantConfig):
            raise ValueError("config: must be a PlantConfig")
        if rhs not in RHS_IMPLEMENTATIONS:
            raise ValueError(f"rhs: must be one of {RHS_IMPLEMENTATIONS}, got {rhs!r}")
        self.rhs = rhs
        self.vehicle = vehicle
        self.config = config
        self.true_vehicle = vehicle.scaled(
            mass=config.mass_scale, yaw_inertia=config.yaw_inertia_scale,
            cornering_stiffness=config.cornering_stiffness_scale,
            friction_coefficient=config.friction_scale)
        tv = self.true_vehicle
        n = tv.n_wheels
        self._n = n
        pos = tv.wheel_positions
        self._px, self._py = pos[:, 0].copy(), pos[:, 1].copy()
        self._omega = slice(_BODY, _BODY + n)
        self._delta = slice(_BODY + n, _BODY + 2 * n)
        self._kappa = slice(_BODY + 2 * n, _BODY + 3 * n)
        self._tan_alpha = slice(_BODY + 3 * n, _BODY + 4 * n)
        self._size = _BODY + 4 * n + 2  # + lagged ax, ay
        # Tire rating: the nominal vehicle's mean wheel load (the payload error loads the tires more).
        self._fz_nominal = vehicle.mass * GRAVITY / n
        self._fz_static = tv.static_wheel_loads
        axle_static = self._fz_static[0::2] * 2.0
        ax_pos = np.asarray(tv.axle_x)
        centred = ax_pos - ax_pos.mean()
        # Longitudinal transfer per axle per m/s^2 (affine in x, sums to 0, moment -m h a_x).
        self._axle_static = axle_static
        self._long_gain = -tv.mass * tv.cg_height * centred / np.sum(centred * centred)
        # Lateral transfer (left -> right) per axle per m/s^2, in proportion to static axle load.
        self._lat_gain = tv.cg_height * axle_static / (tv.track * GRAVITY)
        self._weight = tv.mass * GRAVITY
        self._tire_model = mf.MagicFormulaTire(
            tv.cornering_stiffness, tv.friction_coefficient, self._fz_nominal,
            lateral_shape=config.mf_lateral_shape, lateral_curvature=config.mf_lateral_curvature,
            stiffness_peak_load=config.mf_stiffness_peak_load,
            mu_load_sensitivity=config.mf_mu_load_sensitivity if config.tire_model == "magic_formula"
            else 0.0,
            longitudinal_stiffness=config.mf_longitudinal_stiffness,
            longitudinal_shape=config.mf_longitudinal_shape,
            longitudinal_curvature=config.mf_longitudinal_curvature,
            combined_lateral=config.mf_combined_lateral,
            combined_longitudinal=config.mf_combined_longitudinal)
        self._inv_mass = 1.0 / tv.mass
        self._inv_inertia = 1.0 / tv.yaw_inertia
        self._inv_sigma_lon = 1.0 / config.relaxation_length_lon
        self._inv_sigma_lat = 1.0 / config.relaxation_length_lat
        self._inv_tau_load = 1.0 / config.load_transfer_time_constant
        self._inv_low_speed = 1.0 / config.low_speed_damping_speed
        self._rolling_gain = config.rolling_resistance * tv.wheel_radius
        self._inv_rolling_speed = 1.0 / config.rolling_resistance_speed
        self._kernel = None
        if rhs == "numba":
            from . import fast_rhs  # numba is imported (and the kernel loaded) only when used

            self._kernel = fast_rhs
            self._kernel_args = (fast_rhs.kernel_constants(self), self._px, self._py,
                                 self._axle_static, self._long_gain, self._lat_gain, self._fz_static)
        self.reset()
        if self._kernel is not None:  # compile or load the kernel now, not in the first step
            zeros = np.zeros(n)
            self._kernel.rk4_steps(self._s, zeros, zeros, config.dt, 1, *self._kernel_args)

    # ------------------------------------------------------------------ public API
    def reset(self, x: float = 0.0, y: float = 0.0, psi: float = 0.0, vx: float = 0.0, vy: float = 0.0,
              r: float = 0.0, delta: ArrayLike | None = None, seed: int | None = None) -> PlantState:
        """Place the plant in steady motion: body velocities vx, vy (m/s), r (rad/s), wheels at
        `delta` (rad, default 0) rolling without slip, tire slips and load transfer at their
        steady values for that motion. Re-seeds the noise generator (config.seed unless `seed`)."""
        values = {"x": x, "y": y, "psi": psi, "vx": vx, "vy": vy, "r": r}
        for name, value in values.items():
            if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)):
                raise ValueError(f"reset: {name} must be a finite number, got {value!r}")
        tv, n = self.true_vehicle, self._n
        delta = np.zeros(n) if delta is None else self._check_vector(delta, "delta")
        delta = np.clip(delta, -tv.steer_max, tv.steer_max)
        s = np.zeros(self._size)
        s[:_BODY] = [x, y, psi, vx, vy, r]
        v_lon, v_lat = self._tire_velocities(s, delta)
        s[self._omega] = v_lon / tv.wheel_radius
        s[self._delta] = delta
        s[self._tan_alpha] = v_lat / np.maximum(np.abs(v_lon), self.config.slip_speed_floor)
        s[-2], s[-1] = -r * vy, r * vx
        self._s = s
        self._t = 0.0
        self._rate = np.zeros(n)
        self._rng = np.random.default_rng(self.config.seed if seed is None else seed)
        return self.state

    def step(self, delta_cmd: ArrayLike, wheel_torque: ArrayLike, duration: float) -> PlantState:
        """Advance by `duration` s with commands held: delta_cmd (2N,) rad (clipped to +-steer_max
        by the actuator), wheel_torque (2N,) N m (saturated at +-max_wheel_torque)."""
        cmd = self._check_vector(delta_cmd, "delta_cmd")
        torque = self._check_vector(wheel_torque, "wheel_torque")
        try:
            duration = float(duration)
        except (TypeError, ValueError):
            raise ValueError(f"duration: not a number ({duration!r})") from None
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f"duration: must be positive and finite, got {duration}")
        tv = self.true_vehicle
        cmd = np.clip(cmd, -tv.steer_max, tv.steer_max)
        torque = np.clip(torque, -tv.max_wheel_torque, tv.max_wheel_torque)
        substeps = max(1, math.ceil(duration / self.config.dt - 1e-9))
        h = duration / substeps
        s = self._s.copy()
        if not self.config.steering_actuators:
            s[self._delta] = cmd
        if self._kernel is not None:
            s = self._kernel.rk4_steps(s, cmd, torque, h, substeps, *self._kernel_args)
        else:
            for _ in range(substeps):
                k1 = self._rhs(s, cmd, torque)
                k2 = self._rhs(s + 0.5 * h * k1, cmd, torque)
                k3 = self._rhs(s + 0.5 * h * k2, cmd, torque)
                k4 = self._rhs(s + h * k3, cmd, torque)
                s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                np.clip(s[self._delta], -tv.steer_max, tv.steer_max, out=s[self._delta])
        if not np.all(np.isfinite(s)):
            raise FloatingPointError("TruthPlant.step: integration diverged; state left unchanged")
        self._s = s
        self._t += duration
        self._rate = self._steer_rate(s[self._delta], cmd)
        return self.state

    @property
    def state(self) -> PlantState:
        """True state (no noise)."""
        s = self._s
        return PlantState(self._t, float(s[0]), float(s[1]), float(s[2]), float(s[3]), float(s[4]),
                          float(s[5]), _frozen(s[self._omega]), _frozen(s[self._delta]),
                          _frozen(self._rate))

    def measure(self) -> PlantState:
        """Noisy measurement of the state (config.noise_*; the true state when noise is off).

        Position, heading, yaw rate, wheel angles and wheel speeds get additive noise; speed and
        sideslip are perturbed as (v, beta) and turned back into vx, vy."""
        true = self.state
        cfg = self.config
        if not cfg.measurement_noise:
            return true
        rng, n = self._rng, self._n
        xy = rng.normal(0.0, cfg.noise_position, 2)
        psi, r, v_noise, beta_noise = rng.normal(0.0, 1.0, 4) * [
            cfg.noise_heading, cfg.noise_yaw_rate, cfg.noise_speed, cfg.noise_sideslip]
        v = true.v + v_noise
        beta = true.beta + beta_noise
        return PlantState(true.t, true.x + xy[0], true.y + xy[1], true.psi + psi,
                          v * math.cos(beta), v * math.sin(beta), true.r + r,
                          _frozen(true.omega + rng.normal(0.0, cfg.noise_wheel_speed, n)),
                          _frozen(true.delta + rng.normal(0.0, cfg.noise_wheel_angle, n)),
                          true.delta_rate)

    def tire_forces(self) -> TireForces:
        """Tire forces (N) and effective (transient) slips at the current state."""
        s = self._s
        fz = self._loads(s[-2], s[-1]).copy()
        v_lon, v_lat = self._tire_velocities(s, s[self._delta])
        fx, fy = self._tire(s, v_lon, v_lat, fz)
        return TireForces(fx, fy, fz, s[self._kappa].copy(), np.arctan(s[self._tan_alpha]))

    @property
    def wheel_load_sum(self) -> float:
        """m g of the true vehicle in N (what sum(Fz) must equal)."""
        return self._weight

    # ------------------------------------------------------------------ model
    def _check_vector(self, value: ArrayLike, name: str) -> np.ndarray:
        try:
            array = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: not numeric") from None
        if array.shape != (self._n,):
            raise ValueError(f"{name}: must have shape ({self._n},), got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name}: must be finite")
        return array

    def _tire_velocities(self, s: np.ndarray, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vx, vy, r = s[3], s[4], s[5]
        v_wx = vx - r * self._py
        v_wy = vy + r * self._px
        c, sn = np.cos(delta), np.sin(delta)
        return v_wx * c + v_wy * sn, -v_wx * sn + v_wy * c

    def _steer_rate(self, delta: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        if not self.config.steering_actuators:
            return np.zeros(self._n)
        tv = self.true_vehicle
        return np.clip((cmd - delta) / tv.steer_time_constant, -tv.steer_rate_max, tv.steer_rate_max)

    def _loads(self, ax: float, ay: float) -> np.ndarray:
        """Wheel loads Fz (N) for lagged body accelerations ax, ay (m/s^2)."""
        if not self.config.load_transfer:
            return self._fz_static
        axle = 0.5 * (self._axle_static + self._long_gain * ax)
        shift = self._lat_gain * ay
        fz = np.empty(self._n)
        fz[0::2] = axle - shift
        fz[1::2] = axle + shift
        if fz.min() < 0.0:  # wheel lift: clamp and keep sum(Fz) = m g
            fz = np.maximum(fz, 0.0)
            fz *= self._weight / fz.sum()
        return fz

    def _tire(self, s: np.ndarray, v_lon: np.ndarray, v_lat: np.ndarray,
              fz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tire-frame forces (Fx, Fy) in N from the transient slips in s."""
        cfg = self.config
        kappa = s[self._kappa]
        alpha = np.arctan(s[self._tan_alpha])
        fx, fy, mu = self._tire_model.forces(kappa, alpha, fz, cfg.combined_slip)
        if cfg.tire_model == "fiala":
            tv = self.true_vehicle
            fy = fiala.fiala_lateral_force(alpha, fz, tv.cornering_stiffness, tv.friction_coefficient,
                                           fx if cfg.combined_slip else 0.0)
        fade_arg = np.abs(v_lon) * self._inv_low_speed
        if fade_arg.min() < 1.0:  # low-speed contact-patch damping, cosine fade to 0 at v_low
            fade = 0.5 * (1.0 + np.cos(np.pi * np.minimum(fade_arg, 1.0)))
            slip_lon = s[self._omega] * self.true_vehicle.wheel_radius - v_lon
            fx = fx + fade * cfg.low_speed_damping_lon * slip_lon
            fy = fy - fade * cfg.low_speed_damping_lat * v_lat
        if cfg.combined_slip:
            fx, fy = mf.friction_circle(fx, fy, mu * fz)
        return fx, fy

    def _rhs_compiled(self, s: ArrayLike, cmd: ArrayLike, torque: ArrayLike) -> np.ndarray:
        """The compiled kernel's state derivative (needs rhs="numba"); for the agreement test."""
        out = np.empty(self._size)
        self._kernel.rhs(np.asarray(s, dtype=float), np.asarray(cmd, dtype=float),
                         np.asarray(torque, dtype=float), *self._kernel_args, out)
        return out

    def _rhs(self, s: np.ndarray, cmd: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """State derivative, Python reference implementation (the equations of docs/plant.md)."""
        cfg, tv = self.config, self.true_vehicle
        vx, vy, r, psi = float(s[3]), float(s[4]), float(s[5]), float(s[2])
        delta = s[self._delta]
        fz = self._loads(s[-2], s[-1])
        c, sn = np.cos(delta), np.sin(delta)
        v_wx = vx - r * self._py
        v_wy = vy + r * self._px
        v_lon = v_wx * c + v_wy * sn
        v_lat = v_wy * c - v_wx * sn
        fx, fy = self._tire(s, v_lon, v_lat, fz)
        f_bx = fx * c - fy * sn
        f_by = fx * sn + fy * c
        ax = f_bx.sum() * self._inv_mass
        ay = f_by.sum() * self._inv_mass
        mz = self._px @ f_by - self._py @ f_bx
        d = np.empty(self._size)
        cp, sp = math.cos(psi), math.sin(psi)
        d[0] = vx * cp - vy * sp
        d[1] = vx * sp + vy * cp
        d[2] = r
        d[3] = ax + r * vy
        d[4] = ay - r * vx
        d[5] = mz * self._inv_inertia
        rolling_speed = s[self._omega] * tv.wheel_radius
        floor = cfg.slip_speed_floor
        rolling = self._rolling_gain * fz * np.tanh(rolling_speed * self._inv_rolling_speed)
        d[self._omega] = (torque - tv.wheel_radius * fx - rolling) * (1.0 / tv.wheel_inertia)
        if cfg.steering_actuators:
            rate = (cmd - delta) * (1.0 / tv.steer_time_constant)
            d[self._delta] = np.minimum(np.maximum(rate, -tv.steer_rate_max), tv.steer_rate_max)
        else:
            d[self._delta] = 0.0
        abs_lon = np.abs(v_lon)
        den_lon = np.maximum(np.maximum(abs_lon, np.abs(rolling_speed)), floor)
        d[self._kappa] = (rolling_speed - v_lon - den_lon * s[self._kappa]) * self._inv_sigma_lon
        den_lat = np.maximum(abs_lon, floor)
        d[self._tan_alpha] = (v_lat - den_lat * s[self._tan_alpha]) * self._inv_sigma_lat
        d[-2] = (ax - s[-2]) * self._inv_tau_load
        d[-1] = (ay - s[-1]) * self._inv_tau_load
        return d
