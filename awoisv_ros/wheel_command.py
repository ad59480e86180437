"""Wheel command shaping (ROS-free): theta_R-beta_R -> the per-wheel angle commands sent to the
steering actuators.

Each command's angles come from the ICR geometry (kinematics.wheel_angles_unchecked, the branch
nearest the previous command), are clipped to +-angle_limit (rad), held at the previous command
while the vehicle stands still with no motion demanded (no steering in place), and rate-limited
to rate_max (rad/s) against the previous command over the time since it (s, from the commands'
stamps, bounded to [0, max_dt]). Before the first command the actuators' measured angles, when
known (`prime`), are "the previous command". The node wheel_angles holds one shaper.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from . import kinematics


@dataclass
class StandstillRule:
    """Standstill with no motion demanded: |v| and |set-point| (m/s) below `speed`, or a safe stop."""

    enabled: bool = True
    speed: float = 0.05

    def holds(self, measured_speed: float, set_point_speed: float | None, safe_stop: bool) -> bool:
        """measured_speed: signed (m/s); set_point_speed None: no speed command received yet."""
        if not self.enabled or abs(measured_speed) >= self.speed:
            return False
        return set_point_speed is None or safe_stop or abs(set_point_speed) < self.speed


@dataclass
class WheelCommandShaper:
    """positions (n_wheels, 2) body frame (m); angle_limit (rad); rate_max (rad/s); max_dt (s)."""

    positions: np.ndarray
    angle_limit: float
    rate_max: float
    max_dt: float
    standstill: StandstillRule = field(default_factory=StandstillRule)
    angles: np.ndarray | None = None    # last commanded angles (rad)
    last_t_ns: int | None = None        # stamp of that command (ns)
    actual: np.ndarray | None = None    # measured angles before the first command (rad)
    clipped: int = 0                    # commands with an angle clipped to the limit
    rate_limited: int = 0               # commands with an angle rate-limited
    held: int = 0                       # commands held at standstill

    def prime(self, actual_angles: ArrayLike) -> None:
        """The actuators' measured angles (rad): the rate limit's start for the first command."""
        self.actual = np.asarray(actual_angles, dtype=float)

    def command(self, theta_r: float, beta_r: float, t_ns: int, at_standstill: bool = False
                ) -> tuple[np.ndarray, np.ndarray]:
        """Angles (rad) and rates (rad/s) for one command stamped t_ns; theta_r, beta_r (rad) finite
        and inside (-pi/2, pi/2) (checked by the caller); at_standstill: StandstillRule.holds."""
        previous = self.angles if self.angles is not None else self.actual
        target = kinematics.wheel_angles_unchecked(theta_r, beta_r, self.positions, previous=previous)
        # np.minimum/np.maximum instead of np.clip (same values): a fraction of its call overhead
        clipped = np.minimum(np.maximum(target, -self.angle_limit), self.angle_limit)
        self.clipped += int((clipped != target).any())
        if previous is not None and at_standstill:
            clipped = np.array(previous, dtype=float)
            self.held += 1
        dt = 0.0
        if previous is not None and self.last_t_ns is not None:
            dt = min(max((t_ns - self.last_t_ns) * 1e-9, 0.0), self.max_dt)
        if previous is not None:
            step = self.rate_max * dt
            limited = previous + np.minimum(np.maximum(clipped - previous, -step), step)
            self.rate_limited += int((limited != clipped).any())
            clipped = limited
        rates = (clipped - previous) / dt if previous is not None and dt > 0 else np.zeros_like(clipped)
        self.angles, self.last_t_ns = clipped, t_ns
        return clipped, rates
