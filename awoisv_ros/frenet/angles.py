"""Angle wrapping to the principal interval (-pi, pi]."""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

TWO_PI = 2.0 * math.pi


def wrap_angle(angle: ArrayLike) -> float | np.ndarray:
    """Wrap angle(s) in rad to (-pi, pi]; scalars give a float, arrays an array."""
    if isinstance(angle, float):  # Python's float % is numpy's mod (floored, sign of the divisor)
        wrapped = math.pi - (math.pi - float(angle)) % TWO_PI
        return wrapped + TWO_PI if wrapped <= -math.pi else wrapped
    a = np.asarray(angle, dtype=float)
    wrapped = math.pi - np.mod(math.pi - a, TWO_PI)
    wrapped = np.where(wrapped <= -math.pi, wrapped + TWO_PI, wrapped)
    return float(wrapped) if wrapped.ndim == 0 else wrapped
