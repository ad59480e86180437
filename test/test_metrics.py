"""Tracking metrics (metrics.py): the heading lag behind a moving heading reference."""
import math

import numpy as np
import pytest

from awoisv_ros.metrics import compute_metrics, heading_lag

T = np.arange(0.0, 40.0, 0.02)


def _reference():
    """A heading reference sweeping +-30 deg (period 10 s), rad."""
    return math.radians(30.0) * np.sin(2 * math.pi * T / 10.0)


@pytest.mark.parametrize("tau", [0.0, 0.05, 0.28])
def test_a_delayed_heading_gives_its_delay(tau):
    ref = _reference()
    heading = np.interp(T - tau, T, ref)      # e_psi(t) = e_psi,ref(t - tau)
    rng = np.random.default_rng(1)
    noisy = heading + math.radians(0.5) * rng.standard_normal(T.size) + math.radians(0.3)  # noise, offset
    assert heading_lag(noisy - ref, ref, T) == pytest.approx(tau, abs=0.01)


def test_no_lag_where_the_reference_hardly_moves_or_the_times_are_bad():
    still = np.full(T.size, 0.2)
    assert heading_lag(np.zeros(T.size), still, T) is None
    ref = _reference()
    assert heading_lag(np.zeros(T.size), ref, T[::-1]) is None       # times not increasing
    assert heading_lag(np.zeros(3), ref[:2], T[:3]) is None           # lengths differ


def test_compute_metrics_reports_the_lag_only_with_reference_and_times():
    ref = _reference()
    err = np.interp(T - 0.1, T, ref) - ref
    args = (np.zeros(T.size), err, np.zeros((T.size, 2)), np.full(T.size, 1e-3), np.ones(T.size),
            ["solved"] * T.size)
    assert "heading_lag_s" not in compute_metrics(*args)
    lag = compute_metrics(*args, heading_reference_rad=ref, times_s=T)["heading_lag_s"]
    assert lag == pytest.approx(0.1, abs=0.005)
