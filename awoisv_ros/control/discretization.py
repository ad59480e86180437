"""Exact zero-order-hold discretisation of an affine linear model (scipy matrix exponential).

dx/dt = A x + B u + c, u and c held over a step of length dt gives
x+ = Ad x + Bd u + cd with expm([[A, B, c], [0, 0, 0]] dt) = [[Ad, Bd, cd], [0, I, 0], [0, 0, 1]].
Stable for any dt when A is (unlike forward Euler: SPEC.md, eigenvalues down to -72 1/s at
T_mpc = 0.25 s).

`zoh` calls the compiled core of scipy.linalg.expm (Al-Mohy and Higham's scaling and squaring:
`pick_pade_structure`, `pade_UV_calc` of scipy.linalg._matfuncs_expm) itself for the general,
non-triangular matrix of every control step: the public function's Python (its checks and the
array-API batch wrapper of the `bandwidth` check it calls) costs more than the exponential once
other work has swept the caches between steps (benchmarks.cold_cache). The result is
scipy.linalg.expm's bit for bit (test/test_discretization.py): a scaled matrix that is
triangular, for which scipy takes another branch, goes through scipy.linalg.expm, and so does
everything when the core is missing or, checked once at import on two probe matrices, does not
reproduce scipy.linalg.expm as called here (its private signature has changed between scipy
releases).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

try:
    from scipy.linalg._matfuncs_expm import pade_UV_calc, pick_pade_structure
except ImportError:   # another scipy layout: the public function only
    pick_pade_structure = pade_UV_calc = None


def _expm_core(work: np.ndarray) -> np.ndarray:
    """expm of work[0] (a general float64 matrix: non-zero entries both below and above its
    diagonal) through scipy's compiled core, with work (5, n, n) as its scratch; as the general
    branch of scipy.linalg.expm."""
    order, squarings = pick_pade_structure(work)
    if order < 0:
        raise MemoryError(f"scipy expm core could not allocate its work space (code {order})")
    info = pade_UV_calc(work, order)
    if info != 0:
        if info <= -11:
            raise MemoryError(f"scipy expm core could not allocate its work space (code {info})")
        raise RuntimeError(f"scipy expm core: LAPACK error {info}")
    out = work[0]
    for _ in range(squarings):
        out = out @ out
    return out


_OFF_DIAGONAL: dict[int, tuple[np.ndarray, np.ndarray]] = {}   # n -> flat indices below, above the diagonal


def _triangular(m: np.ndarray) -> bool:
    """True when the square matrix m has no non-zero entry below or none above its diagonal."""
    n = m.shape[0]
    if n not in _OFF_DIAGONAL:
        _OFF_DIAGONAL[n] = (np.flatnonzero(np.tri(n, k=-1)), np.flatnonzero(np.tri(n, k=-1).T))
    below, above = _OFF_DIAGONAL[n]
    flat = m.ravel()
    return not flat.take(below).any() or not flat.take(above).any()


def _expm_scaled(m: np.ndarray, dt: float, work: np.ndarray) -> np.ndarray:
    """expm(dt m) for a float64 m: the core for a general dt m, scipy.linalg.expm otherwise (its
    classification is of the scaled matrix: an entry can underflow to zero)."""
    work[0] = dt * m
    if _triangular(work[0]):
        return expm(work[0])
    return _expm_core(work)


def core_matches_public() -> bool:
    """True when scipy's expm core, called as _expm_core calls it, gives scipy.linalg.expm's
    result bit for bit on two general probe matrices (one without, one with squarings)."""
    if pick_pade_structure is None:
        return False
    probe = np.sin(np.arange(64.0)).reshape(8, 8)   # dense, not triangular
    try:
        return all(np.array_equal(_expm_scaled(probe, dt, np.empty((5, 8, 8))), expm(dt * probe))
                   for dt in (0.01, 10.0))
    except (TypeError, ValueError, RuntimeError, MemoryError):   # another private signature
        return False


USE_CORE = core_matches_public()


def expm_steps(m: np.ndarray, dts: np.ndarray) -> np.ndarray:
    """expm(dt m) for every dt in `dts` (s), shape (k, n, n): scipy.linalg.expm's values (through
    the core for float64 m, through scipy.linalg.expm for other dtypes)."""
    m, dts = np.asarray(m), np.asarray(dts, dtype=float)
    if not USE_CORE or m.dtype != np.float64:
        return expm(dts[:, None, None] * m[None])
    n = m.shape[0]
    work = np.empty((5, n, n))
    out = np.empty((dts.size, n, n))
    for i, dt in enumerate(dts):
        out[i] = _expm_scaled(m, float(dt), work)
    return out


def augmented(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """[[A, B, c], [0, 0, 0]] (nx + nu + 1 square), the matrix whose exponential is the ZOH."""
    nx, nu = b.shape
    m = np.zeros((nx + nu + 1, nx + nu + 1))
    m[:nx, :nx] = a
    m[:nx, nx:nx + nu] = b
    m[:nx, -1] = c
    return m


def zoh(a: np.ndarray, b: np.ndarray, c: np.ndarray, dts: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Ad, Bd, cd) for each step length in `dts` (s): shapes (k, nx, nx), (k, nx, nu), (k, nx)."""
    nx, nu = b.shape
    dts = np.atleast_1d(np.asarray(dts, dtype=float))
    phi = expm_steps(augmented(a, b, c), dts)
    return phi[:, :nx, :nx], phi[:, :nx, nx:nx + nu], phi[:, :nx, -1]
