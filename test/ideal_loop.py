"""Closed loop on an ideal plant: the controller's own nonlinear Frenet model, RK4 at 1 ms."""
import numpy as np

from awoisv_ros.control import MeasuredState, Reference


def run_ideal_loop(ctrl, model, steps, speed, kappa_fn, eref_fn, x0, noise=None, seed=0):
    """Close the loop of `ctrl` on the nonlinear Frenet model at 50 Hz; returns (states, commands)."""
    rng = np.random.default_rng(seed)
    x = np.asarray(x0, dtype=float)
    states, commands = [], []
    n = ctrl.cfg.horizon
    for _ in range(steps):
        s_k = x[0] + max(abs(speed), 0.5) * ctrl.cfg.mpc_period * np.arange(n + 1)
        meas = x + (0.0 if noise is None else np.asarray(noise) * rng.standard_normal(5))
        cmd = ctrl.step(MeasuredState(*meas, speed), Reference(kappa_fn(s_k), eref_fn(s_k)))
        u = np.array([cmd.theta_R, cmd.beta_R])
        for _ in range(20):
            h, k = 0.001, kappa_fn(x[0])
            k1 = model.f(x, u, k, speed)
            k2 = model.f(x + h / 2 * k1, u, k, speed)
            k3 = model.f(x + h / 2 * k2, u, k, speed)
            k4 = model.f(x + h * k3, u, k, speed)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        states.append(x.copy())
        commands.append(cmd)
    return np.array(states), commands
