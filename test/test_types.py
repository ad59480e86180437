"""validate_inputs: every refusal of a reference has its reason, and references just inside
every bound are accepted (boundaries included)."""
import math

import numpy as np
import pytest

from awoisv_ros.control import MpcConfig
from awoisv_ros.control.types import MeasuredState, Reference, validate_inputs

N = 20
CFG = MpcConfig()


def _ref(kappa=0.0, e_ref=0.0, at=5):
    k, e = np.full(N + 1, 0.01), np.zeros(N + 1)
    k[at], e[at] = kappa, e_ref
    return Reference(k, e)


def _meas(d=0.1):
    return MeasuredState(0.0, d, 0.0, 0.0, 0.0, 3.0)


@pytest.mark.parametrize("ref, meas, reason", [
    (_ref(kappa=math.nan), _meas(), "reference has NaN/Inf values"),
    (_ref(e_ref=math.nan, at=N), _meas(), "reference has NaN/Inf values"),
    (_ref(kappa=-math.inf, at=0), _meas(), "reference has NaN/Inf values"),
    (_ref(e_ref=math.pi / 2), _meas(), "reference relative heading outside (-pi/2, pi/2)"),
    (_ref(e_ref=-2.0), _meas(), "reference relative heading outside (-pi/2, pi/2)"),
    (_ref(kappa=1.0 + 1e-12), _meas(), "reference curvature above 1 1/m"),
    (_ref(kappa=-0.9), _meas(d=1.0), "|kappa d| >= 0.9: the vehicle is near the path's centre of curvature"),
    (_ref(kappa=0.5), _meas(d=-1.9), "|kappa d| >= 0.9: the vehicle is near the path's centre of curvature"),
])
def test_each_bad_reference_is_refused_with_its_reason(ref, meas, reason):
    assert validate_inputs(meas, ref, N, CFG) == reason


@pytest.mark.parametrize("ref, meas", [
    (_ref(e_ref=math.nextafter(math.pi / 2, 0.0)), _meas()),
    (_ref(kappa=1.0), _meas(d=0.0)),
    (_ref(kappa=-0.5), _meas(d=math.nextafter(1.8, 0.0))),
    (Reference(np.r_[np.zeros(N + 1), math.nan], np.r_[np.zeros(N + 1), 3.0]), _meas()),
])
def test_good_references_at_the_bounds_are_accepted(ref, meas):
    """Just inside every bound; samples beyond the horizon (N + 1 onwards) are not looked at."""
    assert validate_inputs(meas, ref, N, CFG) == ""
