"""Tests for the scenario files config/scenarios/*.yaml and awoisv_ros.frenet.load_scenario."""
import math
from pathlib import Path

import numpy as np
import pytest

from awoisv_ros.frenet import available_scenarios, load_scenario, scenario_dirs
from awoisv_ros.kinematics import MotionMode, motion_mode, wheel_angles
from awoisv_ros.vehicle import VehicleParams

KAPPA_MAX = 1.0 / 22.0              # 1/m, paper: curvature radius within [-22, 22] m
E_PSI_MAX = math.radians(30.0)      # rad, paper: reference relative heading within [-30, 30] deg
STEER_RATE_MAX = math.radians(90.0)  # rad/s, SPEC: wheel steering rate bound
R_MAX = 0.3                          # rad/s, SPEC: yaw-rate bound
CASES = ("case1", "case2", "case3")

SOURCE_SCENARIO_DIR = Path(__file__).resolve().parents[1] / "config" / "scenarios"


@pytest.fixture(scope="module")
def scenarios():
    return {name: load_scenario(name) for name in CASES}


def reference_inputs(path):
    """Kinematic (theta_R, beta_R) the reference asks for at d = 0: the body yaws at
    v (kappa + de_psi_ref/ds) = v tan(theta_R) while crabbing with beta_R = -e_psi_ref."""
    tan_theta = path.kappa + np.gradient(path.e_psi_ref, path.s)
    return np.arctan(tan_theta), -path.e_psi_ref, tan_theta


def test_all_scenario_files_load(scenarios):
    names = set(available_scenarios())
    assert set(CASES) <= names
    assert scenario_dirs()[0] == SOURCE_SCENARIO_DIR
    for name in names:
        sc = load_scenario(name)
        assert sc.name == name and sc.description
        assert sc.path.length > 0.0 and sc.stop_s == pytest.approx(sc.path.length)
        assert sc.max_time == pytest.approx(1.5 * sc.nominal_duration)
    assert load_scenario(SOURCE_SCENARIO_DIR / "case1.yaml").path.length == scenarios["case1"].path.length


@pytest.mark.parametrize("name", CASES)
def test_scenarios_respect_the_paper_bounds(scenarios, name):
    path = scenarios[name].path
    assert np.max(np.abs(path.kappa)) <= KAPPA_MAX + 1e-9
    assert np.max(np.abs(path.e_psi_ref)) <= E_PSI_MAX + 1e-9
    assert np.max(np.abs(path.kappa)) == pytest.approx(KAPPA_MAX, rel=1e-3)  # the bound is used


@pytest.mark.parametrize("name, speed", [("case1", 8.0), ("case2", None), ("case3", None)])
def test_reference_itself_respects_steering_rate_and_yaw_rate(name, speed):
    path = load_scenario(name, speed=speed).path
    theta, beta, tan_theta = reference_inputs(path)
    v = path.v_ref
    assert np.max(np.abs(v * tan_theta)) <= R_MAX
    delta = wheel_angles(theta, beta, VehicleParams.default().wheel_positions)
    v_mid = 0.5 * (v[1:] + v[:-1])
    rate = np.abs(np.diff(delta, axis=0)) / np.diff(path.s)[:, None] * v_mid[:, None]
    assert np.max(rate) <= STEER_RATE_MAX


def test_case1_shape_speed_override_and_duration(scenarios):
    sc = scenarios["case1"]
    path = sc.path
    assert sc.speed_sweep == (2.0, 4.0, 6.0, 8.0)
    assert np.max(path.e_psi_ref) == pytest.approx(E_PSI_MAX, abs=1e-6)
    assert np.min(path.e_psi_ref) == pytest.approx(-E_PSI_MAX, abs=1e-6)
    kinds = [span.segment.kind for span in path.segments]
    assert kinds[0] == kinds[-1] == "straight" and "sinusoidal_curvature" in kinds
    for span in (path.segments[0], path.segments[-1]):  # straight lead-in and lead-out
        inside = (path.s > span.start) & (path.s < span.end)
        assert np.all(path.kappa[inside] == 0.0)
    for v in sc.speed_sweep:
        swept = load_scenario("case1", speed=v)
        np.testing.assert_allclose(swept.path.v_ref, v)
        assert swept.initial.v == pytest.approx(v) and swept.speed == pytest.approx(v)
        assert swept.nominal_duration == pytest.approx(path.length / v)
    assert 40.0 <= load_scenario("case1", speed=8.0).nominal_duration <= 60.0
    assert sc.initial_pose() == pytest.approx((0.0, 0.0, 0.0))


def test_case2_is_case1_path_at_5_mps(scenarios):
    one, two = scenarios["case1"].path, scenarios["case2"].path
    for attr in ("s", "x", "y", "psi", "kappa", "e_psi_ref"):
        np.testing.assert_array_equal(getattr(one, attr), getattr(two, attr))
    np.testing.assert_allclose(two.v_ref, 5.0)
    assert set(scenarios["case2"].controllers) == {"C-MPC", "NMPC", "LTVMPC", "T-LTVMPC", "FT-LTVMPC"}


def test_case3_speed_starts_and_ends_at_standstill(scenarios):
    sc = scenarios["case3"]
    v = sc.path.v_ref
    assert v[0] == 0.0 and v[-1] == 0.0 and sc.initial.v == 0.0
    assert np.max(v) == pytest.approx(8.0, abs=1e-9)
    assert sc.speed_profile.command(0.0) > 0.0  # a speed loop can start from rest
    assert 60.0 <= sc.nominal_duration <= 90.0
    slower = load_scenario("case3", speed=6.0)  # override scales the whole profile
    assert np.max(slower.path.v_ref) == pytest.approx(6.0) and slower.path.v_ref[-1] == 0.0


def test_case3_mode_labels_match_the_geometry(scenarios):
    path = scenarios["case3"].path
    vehicle = VehicleParams.default()
    theta, beta, _ = reference_inputs(path)
    labels = set()
    for span in path.segments:
        mode = span.segment.mode
        assert mode is not None, f"segment {span.segment.name!r} has no mode label"
        labels.add(mode)
        inside = (path.s > span.start + 0.1) & (path.s < span.end - 0.1)
        straight = np.all(path.kappa[inside] == 0.0)
        e = path.e_psi_ref[inside]
        constant_e = np.ptp(e) < 1e-12
        if mode is MotionMode.LoSDM:
            assert straight and np.all(e == 0.0)
        elif mode is MotionMode.DSDM:
            assert straight and constant_e and abs(e[0]) > math.radians(5.0)
        else:
            assert mode is MotionMode.LoSM and not (straight and constant_e)
        mid = int(np.argmin(np.abs(path.s - 0.5 * (span.start + span.end))))
        assert motion_mode(float(theta[mid]), float(beta[mid]), vehicle) is mode
    assert labels == {MotionMode.LoSDM, MotionMode.DSDM, MotionMode.LoSM}


def test_load_scenario_errors_inheritance_and_ament_prefix(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="unknown scenario"):
        load_scenario("no_such_case")
    with pytest.raises(ValueError, match="speed: must be > 0"):
        load_scenario("case1", speed=-2.0)
    (tmp_path / "a.yaml").write_text("extends: b\n")
    (tmp_path / "b.yaml").write_text("extends: a\n")
    with pytest.raises(ValueError, match="cycle"):
        load_scenario(tmp_path / "a.yaml")
    (tmp_path / "typo.yaml").write_text("extends: " + str(SOURCE_SCENARIO_DIR / "case1") + "\nspeeed: 3\n")
    with pytest.raises(ValueError, match="unknown key"):
        load_scenario(tmp_path / "typo.yaml")
    (tmp_path / "nospeed.yaml").write_text("segments: [{type: straight, length: 10.0}]\n")
    with pytest.raises(ValueError, match="target speed"):
        load_scenario(tmp_path / "nospeed.yaml")

    share = tmp_path / "prefix" / "share" / "awoisv_ros" / "config" / "scenarios"
    share.mkdir(parents=True)
    (share / "custom.yaml").write_text(
        "name: custom\nspeed: 2.0\ninitial: {d: 0.5, e_psi_deg: 10.0}\n"
        "segments: [{type: straight, length: 10.0}]\n")
    index = tmp_path / "prefix" / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    (index / "awoisv_ros").write_text("")   # the ament index entry colcon installs
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
    sc = load_scenario("custom")
    assert sc.nominal_duration == pytest.approx(5.0)
    assert sc.initial_pose() == pytest.approx((0.0, 0.5, math.radians(10.0)))
    assert sc.finished(10.0, 0.0) and sc.finished(0.0, sc.max_time) and not sc.finished(9.9, 1.0)


def test_stop_rule_ends_on_arc_length_time_or_duration():
    from awoisv_ros.frenet import StopRule
    rule = StopRule(100.0, 84.0)
    assert not rule.finished(99.9, 83.9) and rule.finished(100.0, 0.0) and rule.finished(0.0, 84.0)
    assert rule.within(None) == rule == rule.within(0.0)
    assert rule.within(10.0).finished(0.0, 10.0) and not rule.within(10.0).finished(0.0, 9.99)
    assert rule.within(1e6).max_time == 84.0      # a duration past the scenario's limit changes nothing
    scenario = load_scenario("case3")
    assert scenario.stop_rule() == StopRule(scenario.stop_s, scenario.max_time)
    assert scenario.finished(scenario.stop_s, 0.0) and not scenario.finished(0.0, 0.0)
