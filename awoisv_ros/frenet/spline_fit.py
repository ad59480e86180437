"""Fit a parametric spline through planar points and resample it by arc length (m, rad, 1/m).

FITPACK's splprep fits x(u), y(u) on the chord-length parameter u (periodic for closed paths);
the arc length s(u) is integrated with Gauss-Legendre quadrature on a dense u grid, inverted with
a cubic Hermite interpolant (du/ds = 1/|r'(u)|), and the spline is evaluated at uniform s.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike

from .angles import wrap_angle
from .profiles import finite_number

CUSP_ANGLE = math.radians(150.0)  # heading reversal between consecutive chords counted as a cusp
_GAUSS_U, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_DENSE_PER_DS = 4                 # dense parameter samples per output ds


def clean_points(xy: ArrayLike, closed: bool, dedupe: bool) -> np.ndarray:
    """Validate (n, 2) points; drop a repeated closing point; handle consecutive duplicates."""
    pts = np.asarray(xy, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"xy: must have shape (n, 2), got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("xy: contains NaN or Inf")
    scale = max(1.0, float(np.max(np.abs(pts)))) if pts.size else 1.0
    tol = 1e-9 * scale
    if closed and len(pts) > 1 and np.linalg.norm(pts[-1] - pts[0]) <= tol:
        pts = pts[:-1]
    step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    dup = np.flatnonzero(step <= tol) + 1
    if dup.size:
        if not dedupe:
            raise ValueError(f"xy: duplicate consecutive points at indices {dup[:10].tolist()} "
                             "(pass dedupe=True to drop them)")
        warnings.warn(f"xy: dropped {dup.size} duplicate consecutive point(s)", stacklevel=3)
        pts = np.delete(pts, dup, axis=0)
    if closed and len(pts) > 2 and np.linalg.norm(pts[-1] - pts[0]) <= tol:
        pts = pts[:-1]
    need = 3 if closed else 2
    if len(pts) < need:
        raise ValueError(f"xy: need at least {need} distinct points for a{' closed' if closed else 'n open'} "
                         f"path, got {len(pts)}")
    chords = np.diff(np.vstack([pts, pts[:1]]) if closed else pts, axis=0)
    pairs = np.arange(len(chords) if closed else len(chords) - 1)
    a, b = chords[pairs], chords[(pairs + 1) % len(chords)]
    cos_turn = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    cusps = np.flatnonzero(cos_turn < math.cos(CUSP_ANGLE))
    if cusps.size:
        idx = ((cusps + 1) % len(pts)).tolist()
        raise ValueError(f"xy: cusp (heading reversal > {math.degrees(CUSP_ANGLE):.0f} deg) at point(s) {idx[:10]}")
    return pts


def fit_tables(xy: ArrayLike, smoothing: float | None = None, closed: bool = False, ds: float = 0.05,
               dedupe: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (s, x, y, psi, kappa) sampled at uniform spacing <= ds (m).

    smoothing: None or 0 interpolates the points; otherwise the expected RMS distance (m) of the
    points from the curve (FITPACK smoothing factor = n_points * smoothing^2).
    """
    from scipy.interpolate import CubicHermiteSpline, splev, splprep  # imported where used: CLI start-up

    pts = clean_points(xy, closed, dedupe)
    smooth = 0.0 if smoothing is None else finite_number(smoothing, "smoothing", non_negative=True)
    m = len(pts)
    fit_pts = np.vstack([pts, pts[:1]]) if closed else pts
    degree = min(3, m - 1)
    try:
        tck, _ = splprep(fit_pts.T, s=m * smooth**2, k=degree, per=int(closed))
    except ValueError as exc:
        raise ValueError(f"xy: spline fit failed ({exc})") from None

    polyline = float(np.sum(np.linalg.norm(np.diff(fit_pts, axis=0), axis=1)))
    n_dense = max(64, math.ceil(_DENSE_PER_DS * polyline / ds))
    u = np.linspace(0.0, 1.0, n_dense + 1)
    mid, half = 0.5 * (u[1:] + u[:-1]), 0.5 * np.diff(u)
    gx, gy = splev((mid[:, None] + half[:, None] * _GAUSS_U).ravel(), tck, der=1)
    speed_gauss = np.hypot(gx, gy).reshape(-1, _GAUSS_U.size)
    s_dense = np.concatenate([[0.0], np.cumsum(half * (speed_gauss @ _GAUSS_W))])
    length = float(s_dense[-1])
    if not length > 1e-9 * max(1.0, polyline):
        raise ValueError("xy: path has zero length")
    dx, dy = splev(u, tck, der=1)
    speed = np.hypot(dx, dy)
    turn = np.abs(wrap_angle(np.diff(np.arctan2(dy, dx))))
    if np.min(speed) <= 1e-9 * length or np.max(turn) > CUSP_ANGLE:
        raise ValueError("xy: the fitted spline has a cusp (reduce smoothing or check the points)")

    n = max(1, math.ceil(length / ds - 1e-9))
    s = np.linspace(0.0, length, n + 1)
    u_of_s = CubicHermiteSpline(s_dense, u, 1.0 / speed)(s)
    u_of_s[0], u_of_s[-1] = 0.0, 1.0
    x, y = splev(u_of_s, tck)
    d1x, d1y = splev(u_of_s, tck, der=1)
    d2x, d2y = splev(u_of_s, tck, der=2) if degree >= 2 else (np.zeros_like(s), np.zeros_like(s))
    psi = np.unwrap(np.arctan2(d1y, d1x))
    kappa = (d1x * d2y - d1y * d2x) / np.hypot(d1x, d1y) ** 3
    x, y = np.asarray(x), np.asarray(y)
    if closed:
        x[-1], y[-1], kappa[-1] = x[0], y[0], kappa[0]
        psi[-1] = psi[0] + 2.0 * math.pi * round((psi[-1] - psi[0]) / (2.0 * math.pi))
    return s, x, y, psi, kappa
