"""Reference samples along an MPC horizon."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True, eq=False)
class ReferenceHorizon:
    """Path data at the n + 1 horizon nodes s_k (k = 0..n), each array of shape (n + 1,).

    s: arc length in m where each entry was sampled (wrapped to [0, L) on closed paths, clamped to
    [0, L] on open ones); kappa in 1/m; e_psi_ref and psi_path (unwrapped path heading) in rad;
    v_ref: the path's reference speed at s_k in m/s (equal to v when the path has none);
    v: the speed in m/s used to step from s_k to s_k+1; dt: step in s.
    """

    s: np.ndarray
    kappa: np.ndarray
    e_psi_ref: np.ndarray
    v_ref: np.ndarray
    psi_path: np.ndarray
    v: np.ndarray
    dt: float

    @property
    def n(self) -> int:
        """Number of steps (the arrays hold n + 1 nodes)."""
        return self.s.size - 1


REVERSE_SPEED = 0.3  # m/s: below -this the reference horizon runs backwards along the path


def horizon_speed(v: float) -> float:
    """Speed (m/s) that steps the reference horizon: signed when clearly reversing, else |v|, so
    measurement noise at standstill cannot flip the horizon's direction."""
    return v if v < -REVERSE_SPEED else abs(v)
