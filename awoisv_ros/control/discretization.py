"""Exact zero-order-hold discretisation of an affine linear model (scipy matrix exponential).

dx/dt = A x + B u + c, u and c held over a step of length dt gives
x+ = Ad x + Bd u + cd with expm([[A, B, c], [0, 0, 0]] dt) = [[Ad, Bd, cd], [0, I, 0], [0, 0, 1]].
Stable for any dt when A is (unlike forward Euler: SPEC.md, eigenvalues down to -72 1/s at
T_mpc = 0.25 s).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm


def zoh(a: np.ndarray, b: np.ndarray, c: np.ndarray, dts: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Ad, Bd, cd) for each step length in `dts` (s): shapes (k, nx, nx), (k, nx, nu), (k, nx)."""
    nx, nu = b.shape
    dts = np.atleast_1d(np.asarray(dts, dtype=float))
    m = np.zeros((nx + nu + 1, nx + nu + 1))
    m[:nx, :nx] = a
    m[:nx, nx:nx + nu] = b
    m[:nx, -1] = c
    phi = expm(dts[:, None, None] * m[None])
    return phi[:, :nx, :nx], phi[:, :nx, nx:nx + nu], phi[:, :nx, -1]
