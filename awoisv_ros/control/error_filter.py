"""Tube-error estimators (contracts.ErrorEstimator): the raw error of T-LTVMPC (IdentityEstimator)
and the filter of FT-LTVMPC (FilteredError, a filterpy Kalman filter with the hysteresis of Eq. 51).

Model (paper Eqs. 49-50): e+ = A_e e + g + w, y = e + v, with A_e = A + B K_e at the control
period and g = B K_i z the known effect of the integral feedback (zero in the paper's tube),
Q_k = diag(kalman_process_var), R_k = diag(kalman_measurement_var), C = I. Hysteresis: component
i of the output keeps its previous value while the filtered value moves less than epsilon_i.
The filter steps are filterpy's `predict` and `update` functions: the same equations as its
KalmanFilter class (Joseph-form covariance update) without the class's per-call bookkeeping (a
deepcopy of the measurement, copies of the prior and posterior, residual, gain): no faster back
to back (16 vs 14.5 us), but 45-115 us less per FT-LTVMPC step in the interleaved benchmark, where
each step runs with cold caches, as in the 50 Hz loop.
"""
from __future__ import annotations

import numpy as np
from filterpy.kalman import predict, update
from numpy.typing import ArrayLike

from .layout import NX


class IdentityEstimator:
    """T-LTVMPC: the feedback acts on the measured tube error itself."""

    def reset(self) -> None:
        pass

    def update(self, e: np.ndarray, a_e: np.ndarray, drive: np.ndarray | None = None) -> np.ndarray:
        return e


class FilteredError:
    """Kalman filter + hysteresis on the 5-element tube error [s, d, e_psi, beta, r]."""

    def __init__(self, process_var: ArrayLike, measurement_var: ArrayLike, hysteresis: ArrayLike) -> None:
        self.H = np.eye(NX)
        self.Q = np.diag(np.asarray(process_var, dtype=float))
        self.R = np.diag(np.asarray(measurement_var, dtype=float))
        self.eps = np.asarray(hysteresis, dtype=float)
        self.reset()

    def reset(self) -> None:
        self.x = np.zeros(NX)     # filtered error (5,)
        self.P = self.R.copy()    # its covariance (5, 5)
        self.output = np.zeros(NX)

    def update(self, e: np.ndarray, a_e: np.ndarray, drive: ArrayLike | None = None) -> np.ndarray:
        """Filter one error sample e (5,) with transition a_e (5, 5) and known input drive (5,)
        (zero if None; it enters the prediction as an additive input, B = I); returns e_hat (5,)."""
        u = 0.0 if drive is None else np.asarray(drive, dtype=float)
        x, P = predict(self.x, self.P, F=a_e, Q=self.Q, u=u, B=1.0)
        self.x, self.P = update(x, P, np.asarray(e, dtype=float), self.R, H=self.H)
        moved = np.abs(self.x - self.output) >= self.eps
        self.output = np.where(moved, self.x, self.output)
        return self.output.copy()
