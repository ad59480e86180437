"""Time-free speed reference v_ref(s) with acceleration limits (m, m/s, m/s^2).

The profile is the largest speed below the target (limit) v_limit(s) that can be reached from
v_start with acceleration a_accel and still brought down to v_end with deceleration a_decel:
v^2(s) = min over s' of (v_limit(s')^2 + 2 a |s - s'|) on the forward / backward side. v^2 is
piecewise linear in s there (constant-acceleration ramps), so evaluation interpolates v^2.

Starting from standstill: v_ref(0) = 0, so a follower that commands v_ref at its own position would
never move. `command(s)` is the set-point for the speed loop instead: max(v_ref(s), v_creep) up to
the end of the path (v_end beyond it), and the loop limits its acceleration to a_accel. From v = 0
the command is v_creep, the loop accelerates, and because sqrt(2 a s) is exactly the speed of a
vehicle accelerating at a from rest, the command then grows no faster than the loop can follow.
At the end the command falls to v_creep and to v_end = 0 at s = L, so the vehicle stops within
v_creep^2 / (2 a_decel) of the end.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from .profiles import finite_number


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """v_ref(s) on the grid s (m, strictly increasing from 0) plus the speed-loop limits."""

    s: np.ndarray
    v: np.ndarray                 # m/s, reference speed at the grid nodes
    a_accel: float | None = None  # m/s^2 (None: unlimited)
    a_decel: float | None = None  # m/s^2 (None: unlimited)
    v_creep: float = 0.0          # m/s, least commanded speed before the end of the path
    closed: bool = False

    @classmethod
    def from_limits(cls, s: ArrayLike, v_limit: ArrayLike, *, a_accel: float | None = None,
                    a_decel: float | None = None, v_start: float | None = None, v_end: float | None = None,
                    v_creep: float = 0.0, closed: bool = False) -> "SpeedProfile":
        """Acceleration-limited profile below v_limit(s) (m/s); v_start/v_end need a_accel/a_decel."""
        s = np.asarray(s, dtype=float)
        v2 = np.square(np.asarray(v_limit, dtype=float))
        if s.shape != v2.shape or s.ndim != 1 or s.size < 2:
            raise ValueError("speed profile: s and v_limit must be equal-length 1-D arrays (>= 2 nodes)")
        if not np.all(np.isfinite(v2)) or np.min(v_limit) < 0.0:
            raise ValueError("speed profile: v_limit must be finite and >= 0")
        a_accel = None if a_accel is None else finite_number(a_accel, "speed_profile.a_accel", positive=True)
        a_decel = None if a_decel is None else finite_number(a_decel, "speed_profile.a_decel", positive=True)
        v_creep = finite_number(v_creep, "speed_profile.v_creep", non_negative=True)
        for name, value, accel in (("v_start", v_start, a_accel), ("v_end", v_end, a_decel)):
            if value is None:
                continue
            finite_number(value, f"speed_profile.{name}", non_negative=True)
            if closed:
                raise ValueError(f"speed_profile.{name}: a closed path has no start or end")
            if accel is None:
                raise ValueError(f"speed_profile.{name}: needs "
                                 f"{'a_accel' if name == 'v_start' else 'a_decel'} to ramp to it")
        if closed and (a_accel or a_decel):
            # Periodic limits: run the passes over three laps and keep the middle one.
            n, length = s.size, s[-1]
            s3 = np.concatenate([s[:-1] - length, s[:-1], s + length])
            v3 = _passes(s3, np.concatenate([v2[:-1], v2[:-1], v2]), a_accel, a_decel, None, None)
            v2 = v3[n - 1:2 * n - 1]
        else:
            v2 = _passes(s, v2, a_accel, a_decel, v_start, v_end)
        v = np.sqrt(v2)
        v.flags.writeable = False
        s = s.copy()
        s.flags.writeable = False
        return cls(s, v, a_accel, a_decel, v_creep, closed)

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def peak(self) -> float:
        return float(np.max(self.v))

    @cached_property
    def _interp_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Writable copies of s (m) and v^2 (m^2/s^2) for np.interp, which copies read-only
        tables on every call."""
        return np.array(self.s), np.square(self.v)

    def _wrap(self, s: ArrayLike) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        return np.mod(s, self.length) if self.closed else np.clip(s, 0.0, self.length)

    def __call__(self, s: ArrayLike) -> float | np.ndarray:
        """v_ref(s) in m/s (closed paths wrap s, open paths clamp it to [0, L])."""
        out = np.sqrt(np.interp(self._wrap(s), *self._interp_table))
        return float(out) if out.ndim == 0 else out

    def command(self, s: ArrayLike) -> float | np.ndarray:
        """Speed-loop set-point: max(v_ref, v_creep) before the end of an open path, v_ref after."""
        s = np.asarray(s, dtype=float)
        v = np.sqrt(np.interp(self._wrap(s), *self._interp_table))
        out = np.maximum(v, self.v_creep)
        if not self.closed:
            out = np.where(s < self.length, out, v)
        return float(out) if out.ndim == 0 else out

    @cached_property
    def _slope(self) -> np.ndarray:
        """d(v^2)/ds / 2 per grid interval (m/s^2), computed once (the tables are read-only)."""
        return 0.5 * np.diff(np.square(self.v)) / np.diff(self.s)

    def acceleration(self, s: ArrayLike) -> float | np.ndarray:
        """Feed-forward dv/dt = d(v^2)/ds / 2 in m/s^2 (piecewise constant per grid interval)."""
        slope = self._slope
        i = np.clip(np.searchsorted(self.s, self._wrap(s), side="right") - 1, 0, slope.size - 1)
        out = slope[i]
        return float(out) if out.ndim == 0 else out

    def duration(self, s_from: float = 0.0, s_to: float | None = None, creep: bool = True) -> float:
        """Travel time (s) from s_from to s_to along the profile (exact for constant-acceleration
        intervals: dt = 2 ds / (v_i + v_i+1)); `creep` floors the speed at v_creep. A stretch at
        zero speed gives math.inf."""
        s_to = self.length if s_to is None else s_to
        if not 0.0 <= s_from <= s_to <= self.length:
            raise ValueError(f"duration: need 0 <= s_from <= s_to <= {self.length}, got {s_from}, {s_to}")
        v = np.maximum(self.v, self.v_creep) if creep else self.v
        h, vsum = np.diff(self.s), v[1:] + v[:-1]
        overlap = np.clip(np.minimum(s_to, self.s[1:]) - np.maximum(s_from, self.s[:-1]), 0.0, None) / h
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(overlap > 0.0, 2.0 * h * overlap / vsum, 0.0)
        return float(np.sum(dt))


def _passes(s: np.ndarray, v2: np.ndarray, a_accel: float | None, a_decel: float | None, v_start: float | None,
            v_end: float | None) -> np.ndarray:
    """Forward (acceleration) and backward (deceleration) envelopes on v^2, vectorised."""
    v2 = v2.copy()
    if a_accel is not None:
        if v_start is not None:
            v2[0] = min(v2[0], float(v_start) ** 2)
        v2 = np.minimum(v2, 2.0 * a_accel * s + np.minimum.accumulate(v2 - 2.0 * a_accel * s))
    if a_decel is not None:
        if v_end is not None:
            v2[-1] = min(v2[-1], float(v_end) ** 2)
        back = np.minimum.accumulate((v2 + 2.0 * a_decel * s)[::-1])[::-1]
        v2 = np.minimum(v2, back - 2.0 * a_decel * s)
    return np.maximum(v2, 0.0)
