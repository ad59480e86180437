"""Dead-time compensation of the MPC: the inputs already sent, and the steering actuator's lag,
predicted forward before the QP is solved (Smith-predictor style).

A command computed now reaches the actuators `delay_steps` control periods later (computation and
bus: the transport delay) and the actuators then follow it with a first-order lag (time constant
tau, vehicle file `steer_time_constant`) under a rate limit (`steer_rate_max`). The QP's first
input can only act after that dead time, so the state it starts from is the measurement predicted
over the window with the inputs that will act in it:
- the `delay_steps` commands in transit (oldest first);
- with `actuator_model: lag`, a further round(tau / T) periods in which the lag state (the actuated
  input, estimated from the commands that reached the actuator) keeps converging on the newest
  command: the lag approximated by a dead time tau for the plan, simulated exactly in the window.
The lag state is kept on the input u = [theta_R, beta_R] (the wheel angles are a function of it),
with the rate limit applied to the largest wheel-angle change through the wheel-angle Jacobian.
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np
from numpy.typing import ArrayLike

from .. import kinematics


class DeadTimePredictor:
    """Inputs sent but not yet acting, and the actuated-input (lag) state estimate."""

    def __init__(self, delay_steps: int, actuator_model: str, control_period: float,
                 time_constant: float, rate_max: float, wheel_positions: np.ndarray) -> None:
        self.delay_steps = int(delay_steps)
        self.lag = actuator_model == "lag"
        self.dt = control_period
        self.tau = time_constant
        self.rate_step = rate_max * control_period   # rad per period, largest wheel-angle change
        self._alpha = 1.0 - math.exp(-control_period / time_constant) if self.lag else 1.0
        self.lag_steps = int(round(time_constant / control_period)) if self.lag else 0
        self._pos = wheel_positions
        self.reset()

    @property
    def active(self) -> bool:
        return self.delay_steps + self.lag_steps > 0

    @property
    def window(self) -> float:
        """Length (s) of the dead-time window predicted over."""
        return (self.delay_steps + self.lag_steps) * self.dt

    def reset(self) -> None:
        self.in_transit = deque([np.zeros(2)] * self.delay_steps)
        self.actuated = np.zeros(2)

    def _lag_step(self, u_a: np.ndarray, command: np.ndarray) -> np.ndarray:
        if not self.lag:
            return command.copy()
        du = self._alpha * (command - u_a)
        jac = kinematics.wheel_angle_jacobian_unchecked(u_a[0], u_a[1], self._pos)
        largest = float(np.max(np.abs(jac @ du)))
        if largest > self.rate_step:
            du *= self.rate_step / largest
        return u_a + du

    def sent(self, command: ArrayLike) -> None:
        """Record the command emitted this control period."""
        command = np.asarray(command, dtype=float).copy()
        self.in_transit.append(command)
        self.actuated = self._lag_step(self.actuated, self.in_transit.popleft())

    def window_inputs(self, newest: np.ndarray) -> list[np.ndarray]:
        """Input acting in each control period of the window (mean of the lag state over it);
        `newest` is the last command sent, held after the transit commands."""
        commands = list(self.in_transit) + [np.asarray(newest, dtype=float)] * self.lag_steps
        u_a, out = self.actuated.copy(), []
        for c in commands:
            nxt = self._lag_step(u_a, c)
            out.append(0.5 * (u_a + nxt) if self.lag else nxt)
            u_a = nxt
        return out


def shift_reference(values: np.ndarray, stages: float) -> np.ndarray:
    """Reference samples (one per MPC stage) shifted `stages` stages later by linear interpolation,
    the last sample held beyond the end."""
    values = np.asarray(values, dtype=float)
    idx = np.arange(values.size) + stages
    return np.interp(idx, np.arange(values.size), values)
