"""Tube ingredients: error feedback gain K_e and the box outer approximation of the minimal
robust positively invariant (mRPI) set of the error dynamics, scheduled by speed.

The tube feedback u = u_bar + K [e; z] runs at the control period (50 Hz), so the error dynamics
are discretised at control_period, and K and E are scheduled by the signed speed. The error
vector is [s, d, e_psi, beta, r] and z = [integral of e_d dt, integral of e_psi dt] (m s, rad s):
the integral states reduce the offset a constant model mismatch leaves (the plant's heavier,
softer-tired vehicle needs other inputs than the nominal model in a steady curve; without z the
real state settles at an offset from the nominal one); with integral_leak_time 0 (pure
integrators) the feedback is offset-free, the leaky default removes part of the offset. With
`feedback_integral_weight` = 0 the integrators are off (their gain columns are zero), which is
the paper's plain tube. The paper's Table 3 gain makes A + B K_e unstable with the sign of its
Eq. 48 (spectral radius 1.5-2.7 at 50 Hz, 3-18 at T_mpc); with K = -K_e it is Schur (0.93-0.98
for 1-10 m/s): `feedback_gain='paper'` therefore uses K = -K_e (no integral part). `'lqr'` solves
the DARE instead. The s component is a pure integrator that no input affects: it is excluded
(re-centred each step).
RPI box (Rakovic et al. 2005 with boxes): with W = box(w), find s with |A_e^s| w <= alpha w, then
E = (1 - alpha)^-1 sum_{i<s} |A_e^i| w (elementwise |.|), an outer bound of the mRPI set. The
integrator rows get the disturbance dt w (d, e_psi) so that the series has a convergence test on
them too.
"""
from __future__ import annotations

import bisect
import json
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import solve_discrete_are

from ..vehicle import VehicleParams
from .config import MpcConfig
from .discretization import zoh
from .prediction_model import FrenetModel

NE = 7                  # tube error [s, d, e_psi, beta, r, z_d, z_psi]
SUB = [1, 2, 3, 4]      # (d, e_psi, beta, r): the controllable part of the error
INTEGRATED = [1, 2]     # d and e_psi are integrated into z
Z = [5, 6]


def integrator_decay(dt: float, leak_time: float) -> float:
    """Per-step factor of the (leaky) integrators: z+ = decay z + dt e; 1 for leak_time 0."""
    return 1.0 - dt / leak_time if leak_time > 0 else 1.0


def error_model(model: FrenetModel, speed: float, dt: float,
                leak_time: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(Ad (7, 7), Bd (7, 2)) of the straight-driving linearisation at `speed` (m/s) for a step
    dt (s), with the integrators z+ = decay z + dt [e_d, e_psi] appended (leak_time in s)."""
    f0, a, b = model.linearize(np.zeros(5), np.zeros(2), 0.0, speed)
    ad5, bd5, _ = zoh(a[0], b[0], np.zeros(5), [dt])
    ad, bd = np.eye(NE), np.zeros((NE, 2))
    ad[:5, :5], bd[:5] = ad5[0], bd5[0]
    ad[Z, Z] = integrator_decay(dt, leak_time)
    ad[Z, INTEGRATED] = dt
    return ad, bd


def active_states(k: np.ndarray) -> list:
    """Indices of the error states in the feedback loop: (d, e_psi, beta, r), plus each z_i whose
    gain column is non-zero (an integrator without gain is not part of the loop)."""
    return SUB + [i for i in Z if np.any(k[:, i])]


def spectral_radius(ad: np.ndarray, bd: np.ndarray, k: np.ndarray) -> float:
    """Spectral radius of (A + B K) on the active error states."""
    idx = active_states(k)
    return float(np.max(np.abs(np.linalg.eigvals((ad + bd @ k)[np.ix_(idx, idx)]))))


def paper_gain(cfg: MpcConfig) -> np.ndarray:
    """-K_e of Table 3 as a (2, 7) gain (no integral part)."""
    k = np.zeros((2, NE))
    k[:, :5] = -cfg.k_e_matrix
    return k


def feedback_gain(cfg: MpcConfig, model: FrenetModel, speed: float = 5.0) -> np.ndarray:
    """K (2, 7) for u = u_bar + K [e_hat; z] at `speed` (m/s, < 0 reversing); zero s column.

    'lqr': DARE on the (d, e_psi, beta, r[, z_d, z_psi]) error model at the control period, state
    weight q_diag (floored at 1e-3) and the positive entries of feedback_integral_weight (an
    integrator with weight 0 is off), input weight the MPC's (MpcConfig.input_weight:
    r_feedforward_diag, or r_diag with input_reference absolute) x feedback_input_weight. 'paper':
    -K_e of Table 3 (no integral part), which is a forward-driving gain: in reverse (where dd/dt
    changes sign) the DARE gain is used instead, with the integral part when
    feedback_integral_weight asks for one.
    """
    if cfg.feedback_gain == "paper" and speed > 0:
        return paper_gain(cfg)
    ad, bd = error_model(model, speed, cfg.control_period, cfg.integral_leak_time)
    q_int = np.asarray(cfg.feedback_integral_weight, dtype=float)
    idx = SUB + [i for i, q_i in zip(Z, q_int) if q_i > 0]
    q = np.diag(np.maximum(np.concatenate([np.asarray(cfg.q_diag)[SUB], q_int[q_int > 0]]), 1e-3))
    r = np.diag(cfg.input_weight) * cfg.feedback_input_weight
    a, b = ad[np.ix_(idx, idx)], bd[idx]
    p = solve_discrete_are(a, b, q, r)
    k = np.zeros((2, NE))
    k[:, idx] = -np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    return k


def gain_fingerprint(cfg: MpcConfig, vehicle: VehicleParams) -> dict:
    """The configuration the gains and tube depend on (to tell whether a stored table is current):
    the controller settings and every vehicle parameter of the prediction model."""
    return {"vehicle": {f.name: getattr(vehicle, f.name) if f.name != "axle_x" else list(vehicle.axle_x)
                        for f in fields(vehicle)},
            "feedback_gain": cfg.feedback_gain, "feedback_input_weight": cfg.feedback_input_weight,
            "feedback_integral_weight": list(cfg.feedback_integral_weight),
            "integral_leak_time": cfg.integral_leak_time,
            "q_diag": list(cfg.q_diag), "input_weight": list(cfg.input_weight), "k_e": list(cfg.k_e),
            "control_period": cfg.control_period}


def rpi_box(a_e: np.ndarray, w: np.ndarray, alpha: float = 0.05, exact_terms: int = 5000) -> np.ndarray:
    """Half-widths of a box containing the mRPI set of e+ = a_e e + w, |w| <= w elementwise.

    The series is summed term by term for `exact_terms` terms; slower modes (slow integrators)
    then continue by doubling, S_2m <= S_m + |A^m| S_m, a looser but still outer bound.
    Raises ValueError if a_e is not Schur or w has non-positive entries.
    """
    w = np.asarray(w, dtype=float)
    if np.any(w <= 0):
        raise ValueError("rpi_box: disturbance half-widths must be positive")
    if np.max(np.abs(np.linalg.eigvals(a_e))) >= 1.0:
        raise ValueError("rpi_box: error dynamics are not Schur stable; no bounded tube exists")
    total = np.zeros_like(w)
    power = np.eye(a_e.shape[0])
    for _ in range(exact_terms):
        term = np.abs(power) @ w
        if np.all(term <= alpha * w):
            return total / (1.0 - alpha)
        total += term
        power = a_e @ power
    for _ in range(64):
        total = total + np.abs(power) @ total
        power = power @ power
        if np.all(np.abs(power) @ w <= alpha * w):
            return total / (1.0 - alpha)
    raise ValueError("rpi_box: series did not converge")


@dataclass(frozen=True)
class TubeTable:
    """Gain K(v) and RPI half-widths h(v) on [s, d, e_psi, beta, r, z_d, z_psi] at a grid of
    signed speeds (m/s), linearly interpolated in v (so the lateral gains pass through ~0 at
    standstill)."""

    speeds: np.ndarray        # (m,) ascending
    half_widths: np.ndarray   # (m, 7)
    gains: np.ndarray         # (m, 2, 7)
    disturbance: np.ndarray   # (5,) per-control-step bound used
    fingerprint: dict

    def __post_init__(self) -> None:
        # per-step lookup (at): the speed grid as floats for bisect, h and K packed in one row per speed
        object.__setattr__(self, "_grid", tuple(float(v) for v in self.speeds))
        object.__setattr__(self, "_rows", np.hstack([self.half_widths, self.gains.reshape(len(self.speeds), -1)]))

    def at(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """(h (7,), K (2, 7)) at `speed`."""
        grid = self._grid
        v = min(max(float(speed), grid[0]), grid[-1])
        j = min(max(bisect.bisect_left(grid, v) - 1, 0), len(grid) - 2)
        t = (v - grid[j]) / (grid[j + 1] - grid[j])
        row = (1 - t) * self._rows[j] + t * self._rows[j + 1]
        return row[:NE], row[NE:].reshape(2, NE)

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps({
            "speeds_mps": self.speeds.tolist(), "half_widths": self.half_widths.tolist(),
            "gains": self.gains.tolist(), "disturbance_per_step": self.disturbance.tolist(),
            "config": self.fingerprint}, indent=1))

    @classmethod
    def load(cls, path: Path) -> "TubeTable":
        data = json.loads(Path(path).read_text())
        return cls(np.asarray(data["speeds_mps"]), np.asarray(data["half_widths"]),
                   np.asarray(data["gains"]), np.asarray(data["disturbance_per_step"]), data["config"])


DEFAULT_SPEEDS = (-5.0, -2.0, -1.0, -0.5, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def synthesize(vehicle: VehicleParams, cfg: MpcConfig, disturbance: ArrayLike,
               speeds: ArrayLike = DEFAULT_SPEEDS) -> TubeTable:
    """Offline: K(v) and the RPI box at each speed for a per-step disturbance box on
    [d, e_psi, beta, r] (units m, rad, rad, rad/s)."""
    model = FrenetModel(vehicle)
    speeds = np.sort(np.asarray(speeds, dtype=float))
    w = np.asarray(disturbance, dtype=float)
    if w.shape != (4,):
        raise ValueError("synthesize: disturbance must have 4 entries (d, e_psi, beta, r)")
    rows, gains = [], []
    for v in speeds:
        k = feedback_gain(cfg, model, v)
        ad, bd = error_model(model, v, cfg.control_period, cfg.integral_leak_time)
        idx = active_states(k)
        w_all = np.concatenate([[0.0], w, cfg.control_period * w[:2]])
        h = np.zeros(NE)
        h[idx] = rpi_box((ad + bd @ k)[np.ix_(idx, idx)], w_all[idx])
        rows.append(h)
        gains.append(k)
    return TubeTable(speeds, np.array(rows), np.array(gains), np.concatenate([[0.0], w]),
                     gain_fingerprint(cfg, vehicle))
