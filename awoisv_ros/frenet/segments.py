"""Analytic path segments (straight, arc, clothoid, sinusoidal curvature) and their sampling.

Each segment defines its curvature kappa(u) in 1/m (> 0 turning left) over the local arc length
u in [0, length]; the heading change is the exact integral of kappa (closed form for every type),
and positions come from Gauss-Legendre quadrature of (cos psi, sin psi) on every grid interval, so
the sampled tables are accurate to rounding. A segment also carries a reference relative heading
e_psi_ref(u) (rad), an optional target speed v_ref(u) (m/s) and an optional intended motion-mode
label, checked against the geometry (see `implied_mode`).

YAML/dict keys (lengths in m, curvatures in 1/m, angles in degrees):
  straight:              length
  arc:                   radius (signed, > 0 left) | radius > 0 + direction (left/right);
                         exactly one of angle_deg (> 0) or length
  clothoid:              length, kappa_start, kappa_end (curvature linear in u)
  sinusoidal_curvature:  length; exactly one of kappa_max or radius_min (amplitude 1/radius_min);
                         exactly one of wavelength or periods; phase_deg (default 0):
                         kappa = kappa_max sin(2 pi u / wavelength + phase)
  every type, optional:  name, mode (LoSDM/DSDM/LoSM/...), e_psi_ref_deg (default 0), v_ref
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..kinematics import MotionMode
from .profiles import Profile, finite_number

SEGMENT_TYPES = ("straight", "arc", "clothoid", "sinusoidal_curvature")
_COMMON_KEYS = {"type", "name", "mode", "e_psi_ref_deg", "v_ref"}
_TYPE_KEYS = {
    "straight": {"length"},
    "arc": {"radius", "direction", "angle_deg", "length"},
    "clothoid": {"length", "kappa_start", "kappa_end"},
    "sinusoidal_curvature": {"length", "kappa_max", "radius_min", "wavelength", "periods", "phase_deg"},
}
_GAUSS_U, _GAUSS_W = np.polynomial.legendre.leggauss(4)
_MAX_E_PSI_REF = 0.5 * math.pi  # rad; |e_psi_ref| >= 90 deg would mean driving sideways/backwards


@dataclass(frozen=True)
class Segment:
    """One analytic segment: curvature law kappa(u) = k0 + k1 u + amp sin(omega u + phase)."""

    kind: str
    length: float             # m
    k0: float = 0.0           # 1/m
    k1: float = 0.0           # 1/m^2
    amp: float = 0.0          # 1/m
    omega: float = 0.0        # rad/m
    phase: float = 0.0        # rad
    e_psi_ref: Profile = Profile("constant", 0.0)
    v_ref: Profile | None = None
    mode: MotionMode | None = None
    name: str = ""

    def curvature(self, u: ArrayLike) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        kappa = self.k0 + self.k1 * u
        if self.amp:
            kappa = kappa + self.amp * np.sin(self.omega * u + self.phase)
        return kappa

    def heading_change(self, u: ArrayLike) -> np.ndarray:
        """Exact integral of kappa from 0 to u, rad."""
        u = np.asarray(u, dtype=float)
        dpsi = self.k0 * u + 0.5 * self.k1 * u * u
        if self.amp:
            dpsi = dpsi + self.amp / self.omega * (math.cos(self.phase) - np.cos(self.omega * u + self.phase))
        return dpsi

    @property
    def is_straight(self) -> bool:
        return self.k0 == 0.0 and self.k1 == 0.0 and self.amp == 0.0

    def implied_mode(self) -> MotionMode:
        """Mode the reference asks for: LoSDM (straight, e_psi_ref = 0), DSDM (straight, constant
        e_psi_ref != 0: crabbing) or LoSM (curved, or e_psi_ref varying so the body must yaw)."""
        if self.is_straight and self.e_psi_ref.is_constant:
            return MotionMode.LoSDM if self.e_psi_ref(0.0, self.length) == 0.0 else MotionMode.DSDM
        return MotionMode.LoSM


@dataclass(frozen=True)
class SegmentSpan:
    """A segment placed on a path: arc length interval [start, end] in m."""

    start: float
    end: float
    segment: Segment


def parse_segment(spec: dict, index: int) -> Segment:
    """Build a Segment from a mapping (see module docstring); ValueError names the bad field."""
    where = f"segments[{index}]"
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: must be a mapping, got {type(spec).__name__}")
    kind = spec.get("type")
    if kind is None:
        raise ValueError(f"{where}: missing key 'type' (one of {SEGMENT_TYPES})")
    if kind not in SEGMENT_TYPES:
        raise ValueError(f"{where}.type: unknown segment type {kind!r}; expected one of {SEGMENT_TYPES}")
    where = f"{where} ({kind})"
    unknown = sorted(set(spec) - _COMMON_KEYS - _TYPE_KEYS[kind])
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed {sorted(_COMMON_KEYS | _TYPE_KEYS[kind])}")

    def number(key: str, **kw: bool) -> float:
        if key not in spec:
            raise ValueError(f"{where}: missing key '{key}'")
        return finite_number(spec[key], f"{where}.{key}", **kw)

    def one_of(a: str, b: str) -> str:
        if (a in spec) == (b in spec):
            raise ValueError(f"{where}: give exactly one of '{a}' or '{b}'")
        return a if a in spec else b

    if kind == "straight":
        geometry = dict(length=number("length", positive=True))
    elif kind == "arc":
        radius = number("radius")
        if "direction" in spec:
            direction = spec["direction"]
            if direction not in ("left", "right"):
                raise ValueError(f"{where}.direction: must be 'left' or 'right', got {direction!r}")
            if radius <= 0.0:
                raise ValueError(f"{where}.radius: must be > 0 when 'direction' is given, got {radius}")
            radius = radius if direction == "left" else -radius
        elif radius == 0.0:
            raise ValueError(f"{where}.radius: must be non-zero (signed, > 0 turns left)")
        if one_of("angle_deg", "length") == "angle_deg":
            length = abs(radius) * math.radians(number("angle_deg", positive=True))
        else:
            length = number("length", positive=True)
        geometry = dict(length=length, k0=1.0 / radius)
    elif kind == "clothoid":
        length = number("length", positive=True)
        k_start, k_end = number("kappa_start"), number("kappa_end")
        geometry = dict(length=length, k0=k_start, k1=(k_end - k_start) / length)
    else:
        length = number("length", positive=True)
        amp = number("kappa_max", positive=True) if one_of("kappa_max", "radius_min") == "kappa_max" \
            else 1.0 / number("radius_min", positive=True)
        wavelength = number("wavelength", positive=True) if one_of("wavelength", "periods") == "wavelength" \
            else length / number("periods", positive=True)
        phase = math.radians(finite_number(spec.get("phase_deg", 0.0), f"{where}.phase_deg"))
        geometry = dict(length=length, amp=amp, omega=2.0 * math.pi / wavelength, phase=phase)

    e_psi_ref = Profile.parse(spec.get("e_psi_ref_deg", 0.0), f"{where}.e_psi_ref_deg", math.pi / 180.0)
    v_ref = Profile.parse(spec["v_ref"], f"{where}.v_ref") if "v_ref" in spec else None
    mode = None
    if "mode" in spec:
        try:
            mode = MotionMode[spec["mode"]]
        except (KeyError, TypeError):
            raise ValueError(f"{where}.mode: unknown motion mode {spec['mode']!r}; "
                             f"expected one of {[m.name for m in MotionMode]}") from None
    segment = Segment(kind, e_psi_ref=e_psi_ref, v_ref=v_ref, mode=mode,
                      name=str(spec.get("name", "")), **geometry)
    if mode is not None and mode is not segment.implied_mode():
        raise ValueError(f"{where}.mode: labelled {mode.name} but the geometry asks for "
                         f"{segment.implied_mode().name} (LoSDM: straight with e_psi_ref = 0; DSDM: "
                         f"straight with constant e_psi_ref != 0; LoSM: curved or e_psi_ref varying)")
    return segment


@dataclass(frozen=True)
class SegmentTables:
    """Sampled tables of a segment chain (arrays of equal length, s strictly increasing from 0)."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray            # unwrapped heading, rad
    kappa: np.ndarray
    e_psi_ref: np.ndarray      # rad
    v_limit: np.ndarray | None  # m/s target speed (None: no segment and no default gives one)
    spans: tuple[SegmentSpan, ...]


def sample_segments(segments: list[Segment], ds: float, start: tuple[float, float, float] = (0.0, 0.0, 0.0),
                    speed: float | None = None) -> SegmentTables:
    """Sample a chain at spacing <= ds (m) from start pose (x m, y m, psi rad).

    Segment boundaries are grid nodes; a boundary node takes the next segment's kappa, e_psi_ref and
    v_ref (a curvature jump is therefore spread over at most one grid interval). `speed` (m/s) is the
    target for segments without their own v_ref.
    """
    if not segments:
        raise ValueError("segments: need at least one segment")
    with_speed = [seg.v_ref is not None for seg in segments]
    if speed is None and any(with_speed) and not all(with_speed):
        missing = with_speed.index(False)
        raise ValueError(f"segments[{missing}]: missing key 'v_ref' (and no default 'speed' is given)")
    has_speed = speed is not None or any(with_speed)
    default_v = Profile("constant", speed if speed is not None else 0.0)
    x0, y0, psi0 = (finite_number(v, f"start[{i}]") for i, v in enumerate(start))
    cols = {k: [] for k in ("s", "x", "y", "psi", "kappa", "e", "v")}
    spans, s0 = [], 0.0
    for index, seg in enumerate(segments):
        n = max(1, math.ceil(seg.length / ds - 1e-9))
        u = np.linspace(0.0, seg.length, n + 1)
        mid, half = 0.5 * (u[1:] + u[:-1]), 0.5 * np.diff(u)
        psi_gauss = psi0 + seg.heading_change(mid[:, None] + half[:, None] * _GAUSS_U)
        x = x0 + np.concatenate([[0.0], np.cumsum(half * (np.cos(psi_gauss) @ _GAUSS_W))])
        y = y0 + np.concatenate([[0.0], np.cumsum(half * (np.sin(psi_gauss) @ _GAUSS_W))])
        e = seg.e_psi_ref(u, seg.length)
        if np.max(np.abs(e)) >= _MAX_E_PSI_REF:
            raise ValueError(f"segments[{index}] ({seg.kind}).e_psi_ref_deg: |e_psi_ref| must stay below "
                             f"90 deg, reaches {math.degrees(np.max(np.abs(e))):.1f} deg")
        v = (seg.v_ref or default_v)(u, seg.length)
        if np.min(v) < 0.0:
            raise ValueError(f"segments[{index}] ({seg.kind}).v_ref: must be >= 0, reaches {np.min(v)}")
        values = dict(s=s0 + u, x=x, y=y, psi=psi0 + seg.heading_change(u), kappa=seg.curvature(u), e=e, v=v)
        last = index == len(segments) - 1
        for key, arr in values.items():
            cols[key].append(arr if last else arr[:-1])
        spans.append(SegmentSpan(s0, s0 + seg.length, seg))
        s0, x0, y0, psi0 = s0 + seg.length, x[-1], y[-1], values["psi"][-1]
    out = {k: np.concatenate(v) for k, v in cols.items()}
    return SegmentTables(out["s"], out["x"], out["y"], out["psi"], out["kappa"], out["e"],
                         out["v"] if has_speed else None, tuple(spans))
