"""Per-segment profiles along the local arc length u in [0, length] (constant, ramp, sinusoid).

Used for the reference relative heading e_psi_ref (YAML key `e_psi_ref_deg`, degrees) and the
target speed v_ref (YAML key `v_ref`, m/s). Accepted forms:
  value                                   constant
  {from: a, to: b, shape: linear|cosine}  ramp; `cosine` = (1 - cos(pi u/L))/2 blend, zero slope at
                                          both ends (joins constants without a kink)
  {amplitude: A, periods: p, phase_deg: phi, offset: c}
                                          c + A sin(2 pi p u/L + phi)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..config_check import is_number

RAMP_SHAPES = ("linear", "cosine")
_RAMP_KEYS = {"from", "to", "shape"}
_SINE_KEYS = {"amplitude", "periods", "phase_deg", "offset"}


def finite_number(value: object, field: str, *, positive: bool = False, non_negative: bool = False) -> float:
    """float(value), or ValueError naming `field` if it is not a finite (positive) number (strict:
    a string or a bool is not a number)."""
    if not is_number(value):
        raise ValueError(f"{field}: must be a number, got {type(value).__name__} {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{field}: must be finite, got {value!r}")
    if positive and out <= 0.0:
        raise ValueError(f"{field}: must be > 0, got {out}")
    if non_negative and out < 0.0:
        raise ValueError(f"{field}: must be >= 0, got {out}")
    return out


@dataclass(frozen=True)
class Profile:
    """A scalar function of the local arc length; parameters already in SI units (rad, m/s)."""

    kind: str                 # "constant", "linear", "cosine" or "sinusoid"
    a: float = 0.0            # constant value, ramp start, or sinusoid offset
    b: float = 0.0            # ramp end, or sinusoid amplitude
    periods: float = 0.0      # sinusoid periods over the segment
    phase: float = 0.0        # sinusoid phase, rad

    @classmethod
    def parse(cls, spec: float | dict, field: str, unit_scale: float = 1.0) -> "Profile":
        """Parse a YAML value; `unit_scale` converts values to SI (pi/180 for degrees)."""
        if not isinstance(spec, dict):
            return cls("constant", finite_number(spec, field) * unit_scale)
        keys = set(spec)
        if keys & _RAMP_KEYS and keys & _SINE_KEYS:
            raise ValueError(f"{field}: mixes ramp keys {sorted(_RAMP_KEYS)} and sinusoid keys {sorted(_SINE_KEYS)}")
        if keys & _RAMP_KEYS:
            _require(spec, field, _RAMP_KEYS, {"from", "to"})
            shape = spec.get("shape", "linear")
            if shape not in RAMP_SHAPES:
                raise ValueError(f"{field}.shape: must be one of {RAMP_SHAPES}, got {shape!r}")
            return cls(shape, finite_number(spec["from"], f"{field}.from") * unit_scale,
                       finite_number(spec["to"], f"{field}.to") * unit_scale)
        _require(spec, field, _SINE_KEYS, {"amplitude", "periods"})
        return cls("sinusoid",
                   finite_number(spec.get("offset", 0.0), f"{field}.offset") * unit_scale,
                   finite_number(spec["amplitude"], f"{field}.amplitude") * unit_scale,
                   finite_number(spec["periods"], f"{field}.periods", positive=True),
                   math.radians(finite_number(spec.get("phase_deg", 0.0), f"{field}.phase_deg")))

    @property
    def is_constant(self) -> bool:
        return self.kind == "constant" or (self.kind in RAMP_SHAPES and self.a == self.b) or (
            self.kind == "sinusoid" and self.b == 0.0)

    def scaled(self, factor: float) -> "Profile":
        """Copy with every value multiplied by factor (phase and periods unchanged)."""
        return Profile(self.kind, self.a * factor, self.b * factor, self.periods, self.phase)

    def __call__(self, u: ArrayLike, length: float) -> np.ndarray:
        """Values at local arc lengths u (m) on a segment of the given length (m)."""
        t = np.asarray(u, dtype=float) / length
        if self.kind == "constant":
            return np.full_like(t, self.a)
        if self.kind == "linear":
            return self.a + (self.b - self.a) * t
        if self.kind == "cosine":
            return self.a + (self.b - self.a) * 0.5 * (1.0 - np.cos(math.pi * t))
        return self.a + self.b * np.sin(2.0 * math.pi * self.periods * t + self.phase)


def _require(spec: dict, field: str, allowed: set, required: set) -> None:
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise ValueError(f"{field}: unknown key(s) {unknown}; allowed {sorted(allowed)}")
    missing = sorted(required - set(spec))
    if missing:
        raise ValueError(f"{field}: missing key(s) {missing}")
