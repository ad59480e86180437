"""Tests for awoisv_ros.frenet: reference paths, projection, horizon lookup, speed profiles."""
import math
import warnings

import numpy as np
import pytest

from awoisv_ros.frenet import ReferencePath, SpeedProfile, wrap_angle

R = 20.0


def circle_path(radius=R, closed=True):
    return ReferencePath.from_segments([{"type": "arc", "radius": radius, "angle_deg": 360.0}], closed=closed)


def hairpin_path():
    """East 20 m, 180 deg left turn of radius 3 m, west 20 m: the two straights are 6 m apart."""
    return ReferencePath.from_segments([
        {"type": "straight", "length": 20.0},
        {"type": "arc", "radius": 3.0, "direction": "left", "angle_deg": 180.0},
        {"type": "straight", "length": 20.0},
    ])


def lemniscate(a=30.0, n=200):
    """Figure eight of Gerono, x = a cos t, y = a sin t cos t; crosses itself at the origin."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([a * np.cos(t), a * np.sin(t) * np.cos(t)])


# ---------------------------------------------------------------- analytic geometry
def test_straight_line_geometry_and_projection():
    psi0 = math.radians(30.0)
    path = ReferencePath.from_segments([{"type": "straight", "length": 50.0}], start=(1.0, 2.0, psi0))
    t, n = np.array([math.cos(psi0), math.sin(psi0)]), np.array([-math.sin(psi0), math.cos(psi0)])
    assert path.length == pytest.approx(50.0, abs=1e-12)
    s = np.linspace(0.0, 50.0, 37)
    np.testing.assert_allclose(path.position(s), np.array([1.0, 2.0]) + s[:, None] * t, atol=1e-9)
    np.testing.assert_allclose(path.heading(s), psi0, atol=1e-12)
    np.testing.assert_allclose(path.curvature(s), 0.0, atol=1e-15)
    for s_true, d_true in ((12.345, 1.5), (40.0, -2.25), (0.3, 0.0)):
        q = np.array([1.0, 2.0]) + s_true * t + d_true * n
        s_est, d_est = path.project(*q)
        assert s_est == pytest.approx(s_true, abs=1e-3)
        assert d_est == pytest.approx(d_true, abs=1e-6)
    assert path.project(*(np.array([1.0, 2.0]) + 10.0 * t + 1.0 * n))[1] > 0.0  # left is positive


@pytest.mark.parametrize("radius", [R, -R])
def test_circle_geometry_and_projection(radius):
    path = circle_path(radius)
    turn = math.copysign(1.0, radius)
    center = np.array([0.0, radius])  # start at the origin heading +x: the centre is on the turn side
    assert path.length == pytest.approx(2.0 * math.pi * R, abs=1e-9)
    s = np.linspace(0.0, path.length, 50)
    np.testing.assert_allclose(path.curvature(s), 1.0 / radius, atol=1e-12)
    np.testing.assert_allclose(path.heading(s), s / radius, atol=1e-9)
    th = s / R
    expected = center + R * np.column_stack([np.sin(th), -turn * np.cos(th)])
    np.testing.assert_allclose(path.position(s), expected, atol=1e-9)
    for angle in (0.3, 2.0, 4.5):
        radial = np.array([math.sin(angle), -turn * math.cos(angle)])
        for offset in (0.7, -1.3):  # offset > 0 moves away from the centre
            s_est, d_est = path.project(*(center + (R + offset) * radial))
            assert s_est == pytest.approx(R * angle, abs=1e-3)
            # outward is to the right of a left turn and to the left of a right turn
            assert d_est == pytest.approx(-turn * offset, abs=1e-9)


def test_from_xy_exact_circle_is_arc_length_parameterised():
    th = np.linspace(0.0, 2.0 * np.pi, 72, endpoint=False)
    path = ReferencePath.from_xy(np.column_stack([R * np.sin(th), R - R * np.cos(th)]), closed=True)
    assert path.length == pytest.approx(2.0 * math.pi * R, abs=1e-3)
    np.testing.assert_allclose(path.kappa, 1.0 / R, atol=1e-3 / R)
    np.testing.assert_allclose(np.diff(path.s), path.length / (path.s.size - 1))
    for angle in (0.1, 1.7, 3.3, 5.9):
        s_est, d_est = path.project(*(np.array([0.0, R]) + (R - 0.5) * np.array([math.sin(angle), -math.cos(angle)])))
        assert s_est == pytest.approx(R * angle, abs=1e-3)
        assert d_est == pytest.approx(0.5, abs=1e-3)


def test_from_xy_smoothing_noisy_circle_recovers_curvature():
    rng = np.random.default_rng(3)
    sigma, th = 0.02, np.linspace(0.0, 2.0 * np.pi, 120, endpoint=False)
    pts = R * np.column_stack([np.cos(th), np.sin(th)]) + rng.normal(0.0, sigma, (th.size, 2))
    smooth = ReferencePath.from_xy(pts, smoothing=sigma, closed=True)
    raw = ReferencePath.from_xy(pts, closed=True)
    err_smooth = np.sqrt(np.mean((smooth.kappa - 1.0 / R) ** 2))
    err_raw = np.sqrt(np.mean((raw.kappa - 1.0 / R) ** 2))
    assert err_smooth < 0.1 / R
    assert np.max(np.abs(smooth.kappa - 1.0 / R)) < 0.2 / R
    assert err_raw > 3.0 * err_smooth  # interpolating the noise is much worse
    assert smooth.length == pytest.approx(2.0 * math.pi * R, abs=0.1)


def test_from_xy_open_polyline_matches_straight_line():
    path = ReferencePath.from_xy([[0.0, 0.0], [3.0, 4.0]])
    assert path.length == pytest.approx(5.0, abs=1e-9)
    np.testing.assert_allclose(path.heading(np.linspace(0.0, 5.0, 7)), math.atan2(4.0, 3.0), atol=1e-9)
    assert path.project(0.0, 5.0) == pytest.approx((4.0, 3.0), abs=1e-6)


# ---------------------------------------------------------------- projection robustness
def test_project_with_hint_stays_on_its_branch_of_a_hairpin():
    path = hairpin_path()
    q = (10.0, 3.5)  # 3.5 m left of the outbound straight, 2.5 m from the return straight
    s_global, d_global = path.project(*q)
    assert s_global == pytest.approx(20.0 + 3.0 * math.pi + 10.0, abs=1e-6)
    assert d_global == pytest.approx(2.5, abs=1e-6)
    s_local, d_local = path.project(*q, s_hint=9.0)
    assert s_local == pytest.approx(10.0, abs=1e-6)
    assert d_local == pytest.approx(3.5, abs=1e-6)


def test_project_tracks_a_figure_eight_through_its_crossing():
    path = ReferencePath.from_xy(lemniscate(), closed=True)
    s_true = np.linspace(0.0, 1.3 * path.length, 900) % path.length
    d_true = 1.5 * np.sin(np.linspace(0.0, 9.0 * np.pi, s_true.size))
    points = path.cartesian(s_true, d_true)
    s_est, global_jumps = s_true[0], 0
    for (qx, qy), s_t, d_t in zip(points, s_true, d_true):
        s_est, d_est = path.project(qx, qy, s_hint=s_est)
        gap = abs(wrap_angle((s_est - s_t) / path.length * 2.0 * math.pi)) * path.length / (2.0 * math.pi)
        assert gap < 1e-6
        assert d_est == pytest.approx(d_t, abs=1e-6)
        if abs(path.project(qx, qy)[0] - s_t) > 1.0:
            global_jumps += 1
    assert global_jumps > 0  # near the crossing the nearest point is on the other branch


def test_project_slides_window_and_clamps_on_open_path():
    path = hairpin_path()
    # hint far behind the true foot point: the window slides forward along the branch
    assert path.project(18.0, -1.0, s_hint=0.0, window=2.0) == pytest.approx((18.0, -1.0), abs=1e-6)
    # beyond the start of an open path: s clamps to 0, d is the left-normal component
    s, d = path.project(-4.0, 1.0)
    assert (s, d) == pytest.approx((0.0, 1.0), abs=1e-9)


def test_closed_path_wraps_and_open_path_clamps():
    path = circle_path()
    L = path.length
    s = np.array([0.0, 3.0, 50.0])
    np.testing.assert_allclose(path.position(s + L), path.position(s), atol=1e-9)
    np.testing.assert_allclose(path.position(s - 2 * L), path.position(s), atol=1e-9)
    np.testing.assert_allclose(path.heading(s + L), path.heading(s) + 2.0 * math.pi, atol=1e-9)
    # across the seam: a point just after s = 0 with a hint just before L
    q = path.cartesian(0.2, 0.4)
    s_est, d_est = path.project(*q, s_hint=L - 0.1)
    assert (s_est, d_est) == pytest.approx((0.2, 0.4), abs=1e-6)
    s_est, _ = path.project(*path.cartesian(L - 0.2, 0.0))
    assert 0.0 <= s_est < L and s_est == pytest.approx(L - 0.2, abs=1e-6)

    line = ReferencePath.from_segments([{"type": "straight", "length": 10.0}])
    np.testing.assert_allclose(line.position([-5.0, 15.0]), [[0.0, 0.0], [10.0, 0.0]], atol=1e-12)


def test_frenet_state_wraps_relative_heading():
    path = circle_path()
    s_true = 30.0
    q = path.cartesian(s_true, -0.8)
    psi_path = path.heading(s_true)
    for rel in (0.4, -2.9, 3.0 * math.pi / 4.0):
        for turns in (-2, 0, 3):
            s, d, e = path.frenet_state(*q, psi_path + rel + 2.0 * math.pi * turns)
            assert (s, d) == pytest.approx((s_true, -0.8), abs=1e-6)
            assert e == pytest.approx(rel, abs=1e-9)
    assert path.frenet_state(*q, psi_path + math.pi)[2] == pytest.approx(math.pi)
    assert path.frenet_state(*q, psi_path - math.pi)[2] == pytest.approx(math.pi)  # (-pi, pi]
    assert wrap_angle(-math.pi) == math.pi and wrap_angle(math.pi) == math.pi
    np.testing.assert_allclose(wrap_angle(np.array([0.1, 7.0, -7.0])), [0.1, 7.0 - 2 * math.pi, -7.0 + 2 * math.pi])


# ---------------------------------------------------------------- horizon
def sine_path(**kw):
    return ReferencePath.from_segments([
        {"type": "straight", "length": 10.0},
        {"type": "sinusoidal_curvature", "length": 120.0, "periods": 2, "radius_min": 25.0,
         "e_psi_ref_deg": {"amplitude": 20.0, "periods": 2, "phase_deg": 90.0}, "v_ref": 6.0},
        {"type": "straight", "length": 20.0, "e_psi_ref_deg": 20.0, "v_ref": {"from": 6.0, "to": 2.0}},
    ], speed=6.0, **kw)


def test_horizon_matches_direct_evaluation():
    path = sine_path()
    h = path.horizon(12.3, 5.0, 0.25, 20)
    assert h.n == 20 and all(a.shape == (21,) for a in (h.s, h.kappa, h.e_psi_ref, h.v_ref, h.psi_path, h.v))
    np.testing.assert_allclose(h.s, 12.3 + 5.0 * 0.25 * np.arange(21), atol=1e-12)
    np.testing.assert_allclose(h.kappa, path.curvature(h.s), atol=1e-12)
    np.testing.assert_allclose(h.e_psi_ref, path.e_psi_ref_at(h.s), atol=1e-12)
    np.testing.assert_allclose(h.psi_path, path.heading(h.s), atol=1e-6)
    np.testing.assert_allclose(h.v_ref, path.v_ref_at(h.s), atol=1e-12)
    np.testing.assert_allclose(h.v, 5.0)
    slow = path.horizon(0.0, 0.0, 0.25, 4, v_min=0.5)  # standstill: the horizon still looks ahead
    np.testing.assert_allclose(slow.s, 0.125 * np.arange(5))
    end = path.horizon(path.length - 1.0, 8.0, 0.25, 5)  # open path: clamps at the end
    assert end.s[-1] == path.length and np.all(np.diff(end.s) >= 0.0)


def test_horizon_with_v_ref_follows_constant_acceleration_kinematics():
    a = 0.8
    path = ReferencePath.from_segments([{"type": "straight", "length": 200.0}], speed=10.0,
                                       speed_profile={"v_start": 0.0, "a_accel": a})
    s0, dt = 5.0, 0.25
    v0 = math.sqrt(2.0 * a * s0)
    h = path.horizon(s0, 123.0, dt, 20, use_v_ref=True)  # v is unused with use_v_ref
    t = dt * np.arange(21)
    np.testing.assert_allclose(h.s, s0 + v0 * t + 0.5 * a * t**2, rtol=1e-5)
    np.testing.assert_allclose(h.v, v0 + a * t, rtol=1e-4)


def test_horizon_on_closed_path_wraps_and_heading_stays_continuous():
    path = circle_path()
    h = path.horizon(path.length - 2.0, 4.0, 0.25, 20)
    assert np.all((h.s >= 0.0) & (h.s < path.length))
    np.testing.assert_allclose(np.diff(h.psi_path), 4.0 * 0.25 / R, atol=1e-9)


# ---------------------------------------------------------------- speed profile
def test_path_tables_are_read_only():
    path = ReferencePath.from_xy(np.column_stack([np.linspace(0.0, 10.0, 11), np.zeros(11)]), v_ref=2.0)
    for name in ("s", "x", "y", "psi", "kappa", "e_psi_ref", "v_ref"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(path, name)[0] = 1.0


def test_speed_profile_trapezoid_and_follower_from_standstill():
    L, v_max, a = 300.0, 8.0, 0.5
    path = ReferencePath.from_segments([{"type": "straight", "length": L}], speed=v_max,
                                       speed_profile={"v_start": 0.0, "v_end": 0.0, "a_accel": a,
                                                      "a_decel": a, "v_creep": 0.3})
    prof = path.speed_profile
    assert path.v_ref[0] == 0.0 and path.v_ref[-1] == 0.0 and prof.peak == pytest.approx(v_max)
    s = np.array([1.0, 20.0, 60.0])
    np.testing.assert_allclose(prof(s), np.sqrt(2.0 * a * s))
    np.testing.assert_allclose(prof(L - s), np.sqrt(2.0 * a * s))
    assert prof.acceleration(10.0) == pytest.approx(a) and prof.acceleration(L - 10.0) == pytest.approx(-a)
    assert prof.command(0.0) == pytest.approx(0.3) and prof.command(L) == 0.0
    expected = 2.0 * v_max / a + (L - v_max**2 / a) / v_max
    assert prof.duration(creep=False) == pytest.approx(expected, abs=1e-3)

    # a speed loop with acceleration limits, commanded by command(s), starts, cruises and stops
    s_pos, v, t, dt = 0.0, 0.0, 0.0, 0.02
    while t < 2.0 * expected and not (s_pos > 0.5 * L and v == 0.0):
        v = v + float(np.clip(2.0 * (prof.command(s_pos) - v), -a * dt, a * dt))
        v = max(v, 0.0)
        s_pos, t = s_pos + v * dt, t + dt
    assert v == 0.0
    assert L <= s_pos <= L + 0.3**2 / (2.0 * a) + 0.05
    assert t == pytest.approx(expected, rel=0.1)


def test_speed_profile_respects_lower_limit_inside_the_path():
    s = np.linspace(0.0, 100.0, 1001)
    limit = np.where((s >= 40.0) & (s <= 60.0), 2.0, 6.0)
    prof = SpeedProfile.from_limits(s, limit, a_accel=1.0, a_decel=0.5)
    assert np.all(prof.v <= limit + 1e-12)
    assert prof(40.0 - 8.0) == pytest.approx(math.sqrt(4.0 + 2 * 0.5 * 8.0), abs=1e-9)  # braking ahead
    assert prof(60.0 + 8.0) == pytest.approx(math.sqrt(4.0 + 2 * 1.0 * 8.0), abs=1e-9)  # accelerating after


# ---------------------------------------------------------------- degenerate input
@pytest.mark.parametrize("xy, match", [
    ([[1.0, 2.0]], "at least 2 distinct"),
    ([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]], "duplicate consecutive"),
    ([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]], "duplicate consecutive"),
    ([[0.0, 0.0], [1.0, np.nan], [2.0, 0.0]], "NaN or Inf"),
    ([[0.0, 0.0], [np.inf, 0.0], [2.0, 0.0]], "NaN or Inf"),
    ([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 0.05]], "cusp"),
    ([0.0, 1.0, 2.0], "shape"),
])
def test_from_xy_rejects_degenerate_input(xy, match):
    with pytest.raises(ValueError, match=match):
        ReferencePath.from_xy(xy)


def test_from_xy_dedupe_and_zero_length():
    with pytest.warns(UserWarning, match="duplicate"):
        path = ReferencePath.from_xy([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]], dedupe=True)
    assert path.length == pytest.approx(2.0, abs=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match="at least 2 distinct"):
            ReferencePath.from_xy([[3.0, 3.0]] * 4, dedupe=True)
    with pytest.raises(ValueError, match="at least 3 distinct"):
        ReferencePath.from_xy([[0.0, 0.0], [1.0, 0.0]], closed=True)


@pytest.mark.parametrize("segments, match", [
    ([], "non-empty"),
    ([{"type": "spiral", "length": 3.0}], "unknown segment type"),
    ([{"length": 3.0}], "missing key 'type'"),
    ([{"type": "straight"}], "missing key 'length'"),
    ([{"type": "straight", "length": 0.0}], "length: must be > 0"),
    ([{"type": "straight", "length": 5.0, "lenght": 5.0}], "unknown key"),
    ([{"type": "arc", "radius": 0.0, "angle_deg": 90.0}], "radius: must be non-zero"),
    ([{"type": "arc", "radius": -10.0, "direction": "left", "angle_deg": 90.0}], "radius: must be > 0"),
    ([{"type": "arc", "radius": 10.0}], "exactly one of 'angle_deg' or 'length'"),
    ([{"type": "arc", "radius": 10.0, "angle_deg": 90.0, "length": 3.0}], "exactly one of"),
    ([{"type": "clothoid", "length": 10.0, "kappa_start": 0.0}], "missing key 'kappa_end'"),
    ([{"type": "sinusoidal_curvature", "length": 10.0, "periods": 1}], "kappa_max' or 'radius_min'"),
    ([{"type": "straight", "length": 5.0, "e_psi_ref_deg": 95.0}], "below 90 deg"),
    ([{"type": "straight", "length": 5.0, "e_psi_ref_deg": {"from": 0.0}}], "missing key"),
    ([{"type": "straight", "length": 5.0, "v_ref": -1.0}], "v_ref: must be >= 0"),
    ([{"type": "straight", "length": 5.0, "v_ref": 2.0}, {"type": "straight", "length": 5.0}], "missing key 'v_ref'"),
    ([{"type": "straight", "length": 5.0, "mode": "DSDM"}], "labelled DSDM"),
    ([{"type": "straight", "length": 5.0, "mode": "Sideways"}], "unknown motion mode"),
    ([{"type": "straight", "length": float("nan")}], "finite"),
])
def test_from_segments_rejects_bad_definitions(segments, match):
    with pytest.raises(ValueError, match=match):
        ReferencePath.from_segments(segments)


def test_from_segments_rejects_bad_closure_speed_profile_and_queries():
    with pytest.raises(ValueError, match="closed"):
        ReferencePath.from_segments([{"type": "arc", "radius": 10.0, "angle_deg": 350.0}], closed=True)
    with pytest.raises(ValueError, match="v_start: needs a_accel"):
        ReferencePath.from_segments([{"type": "straight", "length": 5.0}], speed=2.0, speed_profile={"v_start": 0.0})
    with pytest.raises(ValueError, match="unknown key"):
        ReferencePath.from_segments([{"type": "straight", "length": 5.0}], speed=2.0, speed_profile={"accel": 1.0})
    path = circle_path()
    with pytest.raises(ValueError, match="x: must be finite"):
        path.project(float("nan"), 0.0)
    with pytest.raises(ValueError, match="window"):
        path.project(1.0, 0.0, s_hint=0.0, window=0.0)
    with pytest.raises(ValueError, match="dt > 0"):
        path.horizon(0.0, 1.0, 0.0, 20)
    with pytest.raises(ValueError, match="no speed reference"):
        path.horizon(0.0, 1.0, 0.25, 20, use_v_ref=True)
