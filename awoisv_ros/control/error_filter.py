"""Tube-error estimators (contracts.ErrorEstimator): the raw error of T-LTVMPC (IdentityEstimator)
and the filter of FT-LTVMPC (FilteredError, a filterpy Kalman filter with the hysteresis of Eq. 51).

Model (paper Eqs. 49-50): e+ = A_e e + g + w, y = e + v, with A_e = A + B K_e at the control
period and g = B K_i z the known effect of the integral feedback (zero in the paper's tube),
Q_k = diag(kalman_process_var), R_k = diag(kalman_measurement_var), C = I. Hysteresis: component
i of the output keeps its previous value while the filtered value moves less than epsilon_i.
"""
from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter
from numpy.typing import ArrayLike
from scipy.linalg import lapack

from .layout import NX


def lapack_inverse(s: np.ndarray) -> np.ndarray:
    """Inverse of the innovation covariance S (5, 5) through LAPACK's LU (dgetrf, dgetri), the
    inverse filterpy calls through `KalmanFilter.inv`: numpy.linalg.inv's argument checks and error
    state handling cost more than the LAPACK calls on a cold cache (the filter runs once per 20 ms;
    benchmarks.cold_cache times both). LinAlgError when S is singular (S = P + R with R > 0: not
    expected)."""
    lu, piv, info = lapack.dgetrf(s)
    if info == 0:
        inverse, info = lapack.dgetri(lu, piv)
    if info > 0:
        raise np.linalg.LinAlgError(f"innovation covariance is singular (LAPACK info {info})")
    if info < 0:
        raise ValueError(f"lapack_inverse: argument {-info} refused by LAPACK (S must be a square float matrix)")
    return inverse


class IdentityEstimator:
    """T-LTVMPC: the feedback acts on the measured tube error itself."""

    def reset(self) -> None:
        pass

    def predict(self, a_e: np.ndarray, drive: np.ndarray | None = None) -> None:
        pass

    def correct(self, e: np.ndarray) -> np.ndarray:
        return e

    def update(self, e: np.ndarray, a_e: np.ndarray, drive: np.ndarray | None = None) -> np.ndarray:
        return e


class FilteredError:
    """Kalman filter + hysteresis on the 5-element tube error [s, d, e_psi, beta, r]."""

    def __init__(self, process_var: ArrayLike, measurement_var: ArrayLike, hysteresis: ArrayLike) -> None:
        self.kf = KalmanFilter(dim_x=NX, dim_z=NX)
        self.kf.H = np.eye(NX)
        self.kf.Q = np.diag(np.asarray(process_var, dtype=float))
        self.kf.R = np.diag(np.asarray(measurement_var, dtype=float))
        self.kf.B = np.eye(NX)   # the drive enters the prediction as a known additive input
        self.kf.inv = lapack_inverse
        self.eps = np.asarray(hysteresis, dtype=float)
        self._p0 = self.kf.R.copy()
        self.reset()

    def reset(self) -> None:
        self.kf.x = np.zeros((NX, 1))
        self.kf.P = self._p0.copy()
        self.output = np.zeros(NX)
        self._gain_ready = False   # kf.K and kf.P are the correction's for the current prior

    def update(self, e: np.ndarray, a_e: np.ndarray, drive: ArrayLike | None = None) -> np.ndarray:
        """Filter one error sample e (5,) with transition a_e (5, 5) and known input drive (5,)
        (zero if None): predict, then correct; returns e_hat (5,)."""
        self.predict(a_e, drive)
        return self.correct(e)

    def predict(self, a_e: np.ndarray, drive: ArrayLike | None = None) -> None:
        """Propagate the estimate to the next sample: transition a_e (5, 5), known input drive (5,).
        Also the part of the next correction that needs no sample (the gain and the posterior
        covariance, filterpy's update at zero innovation), so correct() is one gain product."""
        kf = self.kf
        if self._gain_ready:   # a second prediction: from the prior, which the gain's update replaced
            kf.P = kf.P_prior.copy()
        kf.F = a_e
        kf.predict(u=None if drive is None else np.asarray(drive, dtype=float).reshape(NX, 1))
        kf.update(np.dot(kf.H, kf.x), H=kf.H)   # y = 0: x stays the prior
        self._gain_ready = True

    def correct(self, e: np.ndarray) -> np.ndarray:
        """The sample e (5,) into the predicted estimate, then the hysteresis; returns e_hat (5,).
        Without a prediction since the last correction (after a reset, or a second sample) this is
        filterpy's full update on the current estimate."""
        z = np.asarray(e, dtype=float).reshape(NX, 1)
        kf = self.kf
        if self._gain_ready:   # the rest of filterpy's update, with the gain predict() computed
            kf.y = z - np.dot(kf.H, kf.x)
            kf.x = kf.x + np.dot(kf.K, kf.y)
            kf.z, kf.x_post = z.copy(), kf.x.copy()
            kf._log_likelihood = kf._likelihood = kf._mahalanobis = None   # filterpy's lazy caches
            self._gain_ready = False
        else:   # with H given, filterpy takes z as the (5, 1) column it is (no reshaping checks)
            kf.update(z, H=kf.H)
        filtered = kf.x.ravel()
        moved = np.abs(filtered - self.output) >= self.eps
        self.output = np.where(moved, filtered, self.output)
        return self.output.copy()
