"""Arc-length parameterised planar reference path with Frenet projection and horizon lookup.

Global frame: x, y in m; path heading psi in rad CCW from the x axis (stored unwrapped, continuous
in s); curvature kappa in 1/m, > 0 turning left; lateral offset d in m, > 0 left of the path;
e_psi = wrap(psi_body - psi_path(s)) in (-pi, pi].

The path is held as tables on a fine grid in s (spacing <= ds). Between nodes, position and heading
are cubic Hermite interpolants using the exact derivatives (dx/ds = cos psi, dy/ds = sin psi,
dpsi/ds = kappa); kappa, e_psi_ref and v_ref^2 interpolate linearly. Arc lengths outside [0, L]
wrap on closed paths (heading gains the loop's winding 2 pi k per lap) and clamp on open paths.
"""
from __future__ import annotations

import bisect
import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..config_check import Limit, check_number
from .angles import wrap_angle
from .horizon import ReferenceHorizon
from .profiles import finite_number
from .segments import Segment, SegmentSpan, parse_segment, sample_segments
from .speed import SpeedProfile
from .spline_fit import fit_tables
from .yaml_io import read_mapping

DEFAULT_DS = 0.05             # m, table spacing
DS_LIMIT = Limit("m", 1e-3, 10.0)   # accepted table spacing
MAX_LENGTH = 1e5              # m, longest accepted path (100 km)
MAX_NODES = 2_000_000         # table nodes (length / ds), about 0.2 GB of tables
MAX_KAPPA = 10.0              # 1/m, largest accepted |curvature| (radius >= 0.1 m)
DEFAULT_SEARCH_WINDOW = 5.0   # m, half-width of the local projection search around s_hint
HORIZON_MIN_SPEED = 0.5       # m/s, floor on the speed used to step along a horizon
CLOSURE_TOL = 1e-3            # m and rad, allowed closing gap of a closed segment chain
_SPEED_PROFILE_KEYS = {"v_start", "v_end", "a_accel", "a_decel", "v_creep"}


def _read_only(a: np.ndarray) -> np.ndarray:
    view = a.view()
    view.flags.writeable = False
    return view


class ReferencePath:
    """Reference path tables plus evaluation, projection and horizon lookup (see module doc)."""

    def __init__(self, s: ArrayLike, x: ArrayLike, y: ArrayLike, psi: ArrayLike, kappa: ArrayLike, *,
                 e_psi_ref: ArrayLike | None = None, speed_profile: SpeedProfile | None = None,
                 closed: bool = False, segments: tuple[SegmentSpan, ...] = ()) -> None:
        arrays = {"s": s, "x": x, "y": y, "psi": psi, "kappa": kappa}
        arrays["e_psi_ref"] = np.zeros(np.shape(s)) if e_psi_ref is None else e_psi_ref
        arrays = {k: np.asarray(v, dtype=float) for k, v in arrays.items()}
        n = arrays["s"].size
        for name, arr in arrays.items():
            if arr.ndim != 1 or arr.size != n:
                raise ValueError(f"{name}: must be a 1-D array of the same length as s ({n})")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: contains NaN or Inf")
        if n < 2:
            raise ValueError("s: need at least 2 nodes")
        if n > MAX_NODES:
            raise ValueError(f"s: {n} nodes exceed the limit of {MAX_NODES} (length / ds)")
        k_max = float(np.max(np.abs(arrays["kappa"])))
        if k_max > MAX_KAPPA:
            at = float(arrays["s"][int(np.argmax(np.abs(arrays["kappa"])))])
            raise ValueError(f"kappa: |kappa| = {k_max:g} 1/m at s = {at:.3f} m exceeds {MAX_KAPPA:g} 1/m "
                             f"(radius below {1.0 / MAX_KAPPA:g} m)")
        s = arrays["s"]
        if s[0] != 0.0 or np.any(np.diff(s) <= 0.0):
            raise ValueError("s: must start at 0 and increase strictly")
        if closed and math.hypot(arrays["x"][-1] - arrays["x"][0], arrays["y"][-1] - arrays["y"][0]) > CLOSURE_TOL:
            raise ValueError("closed: the last node must coincide with the first")
        if speed_profile is not None and (speed_profile.s.size != n or not np.allclose(speed_profile.s, s)):
            raise ValueError("speed_profile: must be sampled on the path's s grid")
        # Private writable copies, shown read-only by the properties: np.interp copies a read-only
        # table on every call (it asks for a writeable C array), 80 kB per table on a 500 m path.
        self._s, self._x, self._y = (np.array(arrays[k]) for k in ("s", "x", "y"))
        self._psi, self._kappa, self._e = (np.array(arrays[k]) for k in ("psi", "kappa", "e_psi_ref"))
        self._cos, self._sin = np.cos(self._psi), np.sin(self._psi)
        self._closed = bool(closed)
        self._length = float(s[-1])
        self._winding = float(self._psi[-1] - self._psi[0]) if closed else 0.0
        self._ds_max = float(np.max(np.diff(s)))
        self._speed = speed_profile
        self._v2 = None if speed_profile is None else np.square(speed_profile.v)
        self._segments = tuple(segments)
        self._time_tables: dict[float, np.ndarray] = {}
        # the same tables as Python lists for the scalar evaluation of the projection (_frame)
        self._lists = tuple(a.tolist() for a in (self._s, self._x, self._y, self._cos, self._sin,
                                                  self._psi, self._kappa))

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_xy(cls, xy: ArrayLike, smoothing: float | None = None, closed: bool = False, *,
                ds: float = DEFAULT_DS, dedupe: bool = False,
                e_psi_ref: float = 0.0, v_ref: float | None = None) -> "ReferencePath":
        """Spline through (n, 2) points in m (smoothing: None interpolates, else the expected RMS
        point-to-curve distance in m). Consecutive duplicate points raise unless dedupe=True (then
        they are dropped with a warning). e_psi_ref (rad) and v_ref (m/s, None: no speed reference)
        are constants along the path."""
        ds = check_number(ds, "ds", DS_LIMIT)
        s, x, y, psi, kappa = fit_tables(xy, smoothing, closed, ds, dedupe)
        e = finite_number(e_psi_ref, "e_psi_ref")
        if abs(e) >= 0.5 * math.pi:
            raise ValueError(f"e_psi_ref: |e_psi_ref| must be below pi/2, got {e}")
        speed = None
        if v_ref is not None:
            speed = SpeedProfile.from_limits(s, np.full(s.shape, finite_number(v_ref, "v_ref", non_negative=True)),
                                             closed=closed)
        return cls(s, x, y, psi, kappa, e_psi_ref=np.full(s.shape, e), speed_profile=speed, closed=closed)

    @classmethod
    def from_segments(cls, segments: list[Segment | dict] | tuple[Segment | dict, ...], ds: float = DEFAULT_DS, *,
                      speed: float | None = None, speed_profile: dict | None = None,
                      peak_speed: float | None = None, closed: bool = False,
                      start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> "ReferencePath":
        """Chain of analytic segments (mappings as in `segments`, or Segment objects).

        speed: target speed (m/s) of segments without their own v_ref; speed_profile: mapping with
        v_start, v_end, a_accel, a_decel (m/s, m/s^2), v_creep (m/s) for an acceleration-limited
        v_ref(s); peak_speed: scale all target speeds so their maximum equals it (m/s); start:
        (x m, y m, psi rad) of the first node. closed=True requires the chain to end where it began.
        """
        ds = check_number(ds, "ds", DS_LIMIT)
        if not isinstance(segments, (list, tuple)) or not segments:
            raise ValueError("segments: must be a non-empty list")
        parsed = [seg if isinstance(seg, Segment) else parse_segment(seg, i) for i, seg in enumerate(segments)]
        for i, seg in enumerate(parsed):   # bound of |kappa| over the segment, before sampling it
            bound = max(abs(seg.k0), abs(seg.k0 + seg.k1 * seg.length)) + abs(seg.amp)
            if bound > MAX_KAPPA:
                raise ValueError(f"segments[{i}]: |kappa| up to {bound:g} 1/m exceeds {MAX_KAPPA:g} 1/m "
                                 f"(radius below {1.0 / MAX_KAPPA:g} m)")
        length = sum(seg.length for seg in parsed)
        if length > MAX_LENGTH:
            raise ValueError(f"segments: total length {length:g} m exceeds {MAX_LENGTH:g} m")
        if length / ds > MAX_NODES:
            raise ValueError(f"ds: {ds:g} m gives {length / ds:.3g} table nodes over {length:g} m, above the "
                             f"limit of {MAX_NODES} (use a larger ds)")
        if speed is not None:
            speed = finite_number(speed, "speed", non_negative=True)
        if len(tuple(start)) != 3:
            raise ValueError(f"start: must be (x, y, psi), got {start!r}")
        tab = sample_segments(parsed, ds, tuple(start), speed)
        x, y, psi, kappa, e = (np.array(a) for a in (tab.x, tab.y, tab.psi, tab.kappa, tab.e_psi_ref))
        if closed:
            gap = math.hypot(x[-1] - x[0], y[-1] - y[0])
            turns = (psi[-1] - psi[0]) / (2.0 * math.pi)
            if gap > CLOSURE_TOL or abs(turns - round(turns)) * 2.0 * math.pi > CLOSURE_TOL:
                raise ValueError(f"closed: the segments end {gap:.4g} m and "
                                 f"{math.degrees(abs(wrap_angle(psi[-1] - psi[0]))):.3g} deg away from the start")
            x[-1], y[-1], kappa[-1], e[-1] = x[0], y[0], kappa[0], e[0]
            psi[-1] = psi[0] + 2.0 * math.pi * round(turns)
        v_limit = None if tab.v_limit is None else np.array(tab.v_limit)
        if v_limit is not None and closed:
            v_limit[-1] = v_limit[0]
        if peak_speed is not None:
            peak_speed = finite_number(peak_speed, "speed", positive=True)
            if v_limit is None or np.max(v_limit) <= 0.0:
                raise ValueError("speed: cannot override the speed of a path without a positive target speed")
            v_limit *= peak_speed / np.max(v_limit)
        profile = None
        if speed_profile is not None:
            if not isinstance(speed_profile, dict):
                raise ValueError(f"speed_profile: must be a mapping, got {type(speed_profile).__name__}")
            unknown = sorted(set(speed_profile) - _SPEED_PROFILE_KEYS)
            if unknown:
                raise ValueError(f"speed_profile: unknown key(s) {unknown}; allowed {sorted(_SPEED_PROFILE_KEYS)}")
            if v_limit is None:
                raise ValueError("speed_profile: needs target speeds ('speed' or per-segment 'v_ref')")
        if v_limit is not None:
            profile = SpeedProfile.from_limits(tab.s, v_limit, closed=closed, **(speed_profile or {}))
        return cls(tab.s, x, y, psi, kappa, e_psi_ref=e, speed_profile=profile, closed=closed, segments=tab.spans)

    @classmethod
    def from_mapping(cls, data: dict, peak_speed: float | None = None) -> "ReferencePath":
        """Build from a mapping with keys segments, ds, start {x, y, heading_deg}, closed, speed,
        speed_profile (other keys are ignored here)."""
        if "segments" not in data:
            raise ValueError("missing key 'segments'")
        start = data.get("start") or {}
        if not isinstance(start, dict) or set(start) - {"x", "y", "heading_deg"}:
            raise ValueError(f"start: must be a mapping with keys x, y, heading_deg; got {start!r}")
        pose = (finite_number(start.get("x", 0.0), "start.x"), finite_number(start.get("y", 0.0), "start.y"),
                math.radians(finite_number(start.get("heading_deg", 0.0), "start.heading_deg")))
        closed = data.get("closed", False)
        if not isinstance(closed, bool):
            raise ValueError(f"closed: must be true or false, got {closed!r}")
        return cls.from_segments(data["segments"], data.get("ds", DEFAULT_DS), speed=data.get("speed"),
                                 speed_profile=data.get("speed_profile"), peak_speed=peak_speed,
                                 closed=closed, start=pose)

    @classmethod
    def from_yaml(cls, path: str | Path, peak_speed: float | None = None) -> "ReferencePath":
        """Build from a YAML file (a scenario file or a bare path file; `extends` is honoured)."""
        data = read_mapping(path)
        try:
            return cls.from_mapping(data, peak_speed)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    # ----------------------------------------------------------------- tables
    @property
    def length(self) -> float:
        """Total arc length L in m."""
        return self._length

    @property
    def closed(self) -> bool:
        return self._closed

    s = property(lambda self: _read_only(self._s), doc="Table arc lengths, m (read-only).")
    x = property(lambda self: _read_only(self._x), doc="Table x positions, m (read-only).")
    y = property(lambda self: _read_only(self._y), doc="Table y positions, m (read-only).")
    psi = property(lambda self: _read_only(self._psi), doc="Table headings, rad, unwrapped (read-only).")
    kappa = property(lambda self: _read_only(self._kappa), doc="Table curvatures, 1/m (read-only).")
    e_psi_ref = property(lambda self: _read_only(self._e), doc="Table reference relative headings, rad (read-only).")

    @property
    def v_ref(self) -> np.ndarray | None:
        """Table reference speeds in m/s, or None when the path has no speed reference."""
        return None if self._speed is None else self._speed.v

    @property
    def speed_profile(self) -> SpeedProfile | None:
        return self._speed

    @property
    def segments(self) -> tuple[SegmentSpan, ...]:
        """Segment spans of a path built from segments (empty for from_xy paths)."""
        return self._segments

    # ----------------------------------------------------------------- evaluation
    def _locate(self, s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s, dtype=float)
        if self._closed:
            laps = np.floor(s / self._length)
            return np.clip(s - laps * self._length, 0.0, self._length), laps
        return np.clip(s, 0.0, self._length), np.zeros_like(s)

    def _hermite(self, r: np.ndarray, f: np.ndarray, df: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(self._s, r, side="right") - 1, 0, self._s.size - 2)
        h = self._s[i + 1] - self._s[i]
        t = (r - self._s[i]) / h
        t2, t3 = t * t, t * t * t
        return ((2 * t3 - 3 * t2 + 1) * f[i] + (t3 - 2 * t2 + t) * h * df[i]
                + (3 * t2 - 2 * t3) * f[i + 1] + (t3 - t2) * h * df[i + 1])

    def position(self, s: ArrayLike) -> np.ndarray:
        """Points on the path, shape s.shape + (2,), m."""
        r, _ = self._locate(s)
        return np.stack([self._hermite(r, self._x, self._cos), self._hermite(r, self._y, self._sin)], axis=-1)

    def heading(self, s: ArrayLike) -> float | np.ndarray:
        """Path heading psi_path(s), rad, continuous in s (not wrapped)."""
        r, laps = self._locate(s)
        out = self._hermite(r, self._psi, self._kappa) + laps * self._winding
        return float(out) if out.ndim == 0 else out

    def curvature(self, s: ArrayLike) -> float | np.ndarray:
        """kappa(s), 1/m, > 0 turning left."""
        out = np.interp(self._locate(s)[0], self._s, self._kappa)
        return float(out) if out.ndim == 0 else out

    def e_psi_ref_at(self, s: ArrayLike) -> float | np.ndarray:
        """Reference relative heading e_psi_ref(s), rad."""
        out = np.interp(self._locate(s)[0], self._s, self._e)
        return float(out) if out.ndim == 0 else out

    def v_ref_at(self, s: ArrayLike) -> float | np.ndarray:
        """Reference speed v_ref(s), m/s (ValueError if the path has none)."""
        if self._speed is None:
            raise ValueError("v_ref: this path has no speed reference")
        return self._speed(s)

    def cartesian(self, s: ArrayLike, d: ArrayLike) -> np.ndarray:
        """Global point (x, y) in m at arc length s and lateral offset d (> 0 left)."""
        p = self.position(s)
        psi = np.asarray(self.heading(s))
        d = np.asarray(d, dtype=float)
        return p + np.stack([-np.sin(psi) * d, np.cos(psi) * d], axis=-1)

    # ----------------------------------------------------------------- projection
    def project(self, x: float, y: float, s_hint: float | None = None,
                window: float | None = None) -> tuple[float, float]:
        """Foot point of (x, y) on the path: (s in m, d in m, > 0 left).

        Without s_hint: nearest table node over the whole path, then a safeguarded Newton refinement
        of (p(s) - q) . t(s) = 0. With s_hint: the search stays within +-window (m, default
        DEFAULT_SEARCH_WINDOW) of s_hint; if the nearest node lies on the window edge the window
        slides that way (descending the distance), so the result follows the branch of s_hint and
        never jumps to another branch of a self-approaching or looping path. s is wrapped to
        [0, L) on closed paths and lies in [0, L] on open paths; d is the offset of (x, y) along
        the left normal at s (the signed distance wherever the foot point is interior).
        """
        qx, qy = finite_number(x, "x"), finite_number(y, "y")
        if s_hint is None:
            m = self._s.size - 1 if self._closed else self._s.size
            j = int(np.argmin((self._x[:m] - qx) ** 2 + (self._y[:m] - qy) ** 2))
            s_c = float(self._s[j])
        else:
            w = DEFAULT_SEARCH_WINDOW if window is None else finite_number(window, "window", positive=True)
            s_c = self._local_nearest(qx, qy, finite_number(s_hint, "s_hint"), w)
        s_star = self._refine(qx, qy, s_c)
        px, py, psi, _ = self._frame(s_star)
        d = -(qx - px) * math.sin(psi) + (qy - py) * math.cos(psi)
        s_out = s_star % self._length if self._closed else min(max(s_star, 0.0), self._length)
        return float(s_out), float(d)

    def frenet_state(self, x: float, y: float, psi: float, s_hint: float | None = None,
                     window: float | None = None) -> tuple[float, float, float]:
        """(s m, d m, e_psi rad in (-pi, pi]) of a body pose (x, y in m, heading psi in rad)."""
        psi = finite_number(psi, "psi")
        s, d = self.project(x, y, s_hint, window)
        return s, d, wrap_angle(psi - self._frame(s)[2])

    def _frame(self, s: float) -> tuple[float, float, float, float]:
        """(x m, y m, psi rad unwrapped, kappa 1/m) at one arc length: the formulas of position,
        heading and curvature evaluated on floats (the projection calls this about ten times
        per sample; numpy's per-call overhead would dominate)."""
        s, (s_t, x_t, y_t, cos_t, sin_t, psi_t, kappa_t) = float(s), self._lists
        length = self._length
        if self._closed:
            laps = math.floor(s / length)
            r = min(max(s - laps * length, 0.0), length)
        else:
            laps, r = 0, min(max(s, 0.0), length)
        i = min(max(bisect.bisect_right(s_t, r) - 1, 0), len(s_t) - 2)
        h = s_t[i + 1] - s_t[i]
        t = (r - s_t[i]) / h
        t2, t3 = t * t, t * t * t
        h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, (t3 - 2 * t2 + t) * h, 3 * t2 - 2 * t3, (t3 - t2) * h
        x = h00 * x_t[i] + h10 * cos_t[i] + h01 * x_t[i + 1] + h11 * cos_t[i + 1]
        y = h00 * y_t[i] + h10 * sin_t[i] + h01 * y_t[i + 1] + h11 * sin_t[i + 1]
        psi = (h00 * psi_t[i] + h10 * kappa_t[i] + h01 * psi_t[i + 1] + h11 * kappa_t[i + 1]
               + float(laps) * self._winding)
        kappa = kappa_t[i] + t * (kappa_t[i + 1] - kappa_t[i])
        return x, y, psi, kappa

    def _window_nodes(self, a: float, b: float) -> tuple[np.ndarray, slice | np.ndarray]:
        """Unwrapped arc lengths and table indices (a slice on open paths) of the nodes bracketing
        [a, b]."""
        s = self._s
        if not self._closed:   # bisect on the list: np.searchsorted's call overhead dominates here
            s_list = self._lists[0]
            i0 = max(bisect.bisect_right(s_list, a) - 1, 0)
            i1 = min(bisect.bisect_left(s_list, b), s.size - 1)
            idx = slice(i0, max(i1, i0 + 1) + 1)
            return s[idx], idx
        m, L = s.size - 1, self._length
        k0, k1 = math.floor(a / L), math.floor(b / L)
        j0 = k0 * m + int(np.searchsorted(s[:m], a - k0 * L, side="right")) - 1
        j1 = k1 * m + int(np.searchsorted(s[:m], b - k1 * L, side="left"))
        j = np.arange(j0, max(j1, j0 + 1) + 1)
        idx = j % m
        return s[idx] + (j // m) * L, idx

    def _local_nearest(self, qx: float, qy: float, s_hint: float, w: float) -> float:
        if not self._closed:
            s_hint = min(max(s_hint, 0.0), self._length)
        center = s_hint
        for _ in range(min(math.ceil(self._length / w), self._s.size) + 2):  # each slide moves >= 1 node
            s_nodes, idx = self._window_nodes(center - w, center + w)
            j = int(np.argmin((self._x[idx] - qx) ** 2 + (self._y[idx] - qy) ** 2))
            if j == 0 and (self._closed or s_nodes[0] > 0.0):
                center = float(s_nodes[0])
            elif j == s_nodes.size - 1 and (self._closed or s_nodes[-1] < self._length):
                center = float(s_nodes[-1])
            else:
                break
        return float(s_nodes[j])

    def _refine(self, qx: float, qy: float, s_c: float) -> float:
        lo, hi = s_c - self._ds_max, s_c + self._ds_max
        if not self._closed:
            lo, hi = max(lo, 0.0), min(hi, self._length)

        # (p - q) . t, its derivative 1 - kappa d, and the squared distance
        def slope(s: float) -> tuple[float, float, float]:
            px, py, psi, kappa = self._frame(s)
            c, sn = math.cos(psi), math.sin(psi)
            ex, ey = px - qx, py - qy
            return ex * c + ey * sn, 1.0 - kappa * (ex * sn - ey * c), ex * ex + ey * ey

        g_lo, _, dist_lo = slope(lo)
        g_hi, _, dist_hi = slope(hi)
        if g_lo > 0.0 or g_hi < 0.0:  # distance monotone over the bracket: best end or centre
            return min((dist_lo, lo), (slope(s_c)[2], s_c), (dist_hi, hi))[1]
        s = s_c
        for _ in range(60):
            g, gp, _ = slope(s)
            if g < 0.0:
                lo = s
            else:
                hi = s
            s_new = s - g / gp if gp > 0.0 else math.nan
            if not lo < s_new < hi:
                s_new = 0.5 * (lo + hi)
            if abs(s_new - s) < 1e-11 * max(1.0, self._length):
                return s_new
            s = s_new
        return s

    # ----------------------------------------------------------------- horizon
    def _time_table(self, v_min: float) -> np.ndarray:
        table = self._time_tables.get(v_min)
        if table is None:
            v = np.maximum(self._speed.v, v_min)
            table = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(self._s) / (v[1:] + v[:-1]))])
            self._time_tables[v_min] = table
        return table

    def horizon(self, s0: float, v: float, dt: float, n: int, use_v_ref: bool = False,
                v_min: float = HORIZON_MIN_SPEED) -> ReferenceHorizon:
        """Reference at s_k, k = 0..n, stepping s_k+1 = s_k + v_k dt (m, m/s, s).

        use_v_ref=False: v_k = max(v, v_min) for all k (the MPC's constant-speed horizon); a
        negative v (reversing) steps backwards along the path with |v_k| = max(|v|, v_min).
        use_v_ref=True: the path's reference speed, floored at v_min, drives the stepping (exact
        travel-time inversion on the tables; v is then unused). Table lookups only (np.interp).
        """
        if not (math.isfinite(s0) and math.isfinite(v) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"horizon: s0, v must be finite and dt > 0 (got {s0}, {v}, {dt})")
        if int(n) != n or n < 1:
            raise ValueError(f"horizon: n must be a positive integer, got {n}")
        if not v_min > 0.0:
            raise ValueError(f"horizon: v_min must be > 0, got {v_min}")
        k = np.arange(int(n) + 1)
        L = self._length
        if not use_v_ref:
            v_eff = -max(-v, v_min) if v < 0.0 else max(v, v_min)
            s_k = s0 + v_eff * dt * k
            v_k = np.full(k.size, v_eff)
        else:
            if self._speed is None:
                raise ValueError("horizon: use_v_ref=True but the path has no speed reference")
            T = self._time_table(float(v_min))
            if self._closed:
                lap0 = math.floor(s0 / L)
                t = np.interp(s0 - lap0 * L, self._s, T) + lap0 * T[-1] + dt * k
                laps = np.floor(t / T[-1])
                s_k = np.interp(t - laps * T[-1], T, self._s) + laps * L
            else:
                s_k = np.interp(np.interp(s0, self._s, T) + dt * k, T, self._s)
                s_k[0] = s0
            v_k = None
        if self._closed:
            laps = np.floor(s_k / L)
            r = np.clip(s_k - laps * L, 0.0, L)
        else:
            laps, r = 0.0, np.clip(s_k, 0.0, L)
        v_ref = v_k if self._speed is None else np.sqrt(np.interp(r, self._s, self._v2))
        if v_k is None:
            v_k = np.maximum(v_ref, v_min)
        return ReferenceHorizon(
            s=r, kappa=np.interp(r, self._s, self._kappa), e_psi_ref=np.interp(r, self._s, self._e),
            v_ref=v_ref, psi_path=np.interp(r, self._s, self._psi) + laps * self._winding, v=v_k, dt=float(dt))

    def __repr__(self) -> str:
        return (f"ReferencePath(length={self._length:.3f} m, nodes={self._s.size}, closed={self._closed}, "
                f"segments={len(self._segments)}, speed_reference={self._speed is not None})")
