"""Tests of awoisv_ros.vehicle: parameter loading, validation, wheel layout and static loads."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from awoisv_ros.vehicle import GRAVITY, VehicleParams, default_vehicle_file


def _default_dict() -> dict:
    return {f.name: getattr(VehicleParams.default(), f.name) for f in dataclasses.fields(VehicleParams)}


def _with_axles(axle_x) -> VehicleParams:
    return dataclasses.replace(VehicleParams.default(), axle_x=tuple(axle_x))


def test_default_file_loads_and_matches_paper_table_2():
    veh = VehicleParams.default()
    assert veh == VehicleParams.from_yaml(default_vehicle_file())
    assert veh.mass == 10000.0
    assert veh.yaw_inertia == 34823.0
    assert veh.axle_x == (3.55, 1.75, -1.75, -3.55)
    assert veh.track == 2.72
    assert veh.cg_height == 1.21
    assert veh.cornering_stiffness == 40000.0
    assert veh.friction_coefficient == 0.85
    assert veh.wheel_radius == 0.35
    assert veh.steer_max == pytest.approx(math.pi / 2, abs=1e-15)
    assert (veh.n_axles, veh.n_wheels, veh.half_track) == (4, 8, 1.36)


def test_from_yaml_accepts_a_bare_mapping(tmp_path):
    path = tmp_path / "bare.yaml"
    path.write_text(yaml.safe_dump(_default_dict()))
    assert VehicleParams.from_yaml(path) == VehicleParams.default()


@pytest.mark.parametrize("n_axles", [2, 3, 4, 6])
def test_wheel_positions_order_and_shape(n_axles):
    axle_x = np.linspace(2.0, -3.0, n_axles)
    veh = _with_axles(axle_x)
    pos = veh.wheel_positions
    assert pos.shape == (2 * n_axles, 2)
    for i, x in enumerate(axle_x):
        np.testing.assert_allclose(pos[2 * i], [x, veh.half_track])       # axle i, left
        np.testing.assert_allclose(pos[2 * i + 1], [x, -veh.half_track])  # axle i, right
    assert veh.n_wheels == 2 * n_axles == veh.static_wheel_loads.shape[0]


def test_static_loads_symmetric_vehicle_are_equal_and_sum_to_weight():
    veh = VehicleParams.default()
    loads = veh.static_wheel_loads
    assert loads.shape == (8,)
    assert loads.sum() == pytest.approx(veh.mass * GRAVITY, rel=1e-12)
    np.testing.assert_allclose(loads, veh.mass * GRAVITY / 8, rtol=1e-12)


@pytest.mark.parametrize("axle_x", [(1.2, -1.8), (2.0, 0.5, -2.5), (3.0, 1.2, -0.4, -2.9), (4, 3, 1, -1, -2, -3.5)])
def test_static_loads_balance_force_and_pitch_moment(axle_x):
    veh = _with_axles(axle_x)
    loads = veh.static_wheel_loads
    x = veh.wheel_positions[:, 0]
    assert np.all(loads > 0)
    np.testing.assert_allclose(loads[0::2], loads[1::2], rtol=1e-14)  # left = right
    assert loads.sum() == pytest.approx(veh.mass * GRAVITY, rel=1e-12)
    assert abs(np.dot(loads, x)) < 1e-9 * veh.mass * GRAVITY  # no pitch moment about the CG
    # rigid body on equal springs: axle loads are affine in x (exact fit by a line)
    axle_loads = loads[0::2] * 2
    coeffs = np.polyfit(veh.axle_x, axle_loads, 1)
    np.testing.assert_allclose(np.polyval(coeffs, veh.axle_x), axle_loads, rtol=1e-10)


def test_two_axle_loads_are_the_lever_rule():
    a, b = 1.2, 1.8
    veh = _with_axles((a, -b))
    weight = veh.mass * GRAVITY
    np.testing.assert_allclose(veh.static_wheel_loads, np.array([b, b, a, a]) / (a + b) * weight / 2, rtol=1e-12)


@pytest.mark.parametrize(
    "field, value",
    [
        ("axle_x", (2.0,)),                 # N < 2
        ("axle_x", (2.0, float("nan"))),
        ("axle_x", (-1.0, 2.0)),            # not descending
        ("axle_x", (2.0, 2.0, -1.0)),       # not strictly descending
        ("axle_x", (3.0, 1.0)),             # CG behind the last axle
        ("axle_x", (-0.5, -2.0)),           # CG ahead of the first axle
        ("mass", 0.0),
        ("mass", -10.0),
        ("yaw_inertia", float("nan")),
        ("track", float("inf")),
        ("cornering_stiffness", -1.0),
        ("friction_coefficient", 0.0),
        ("wheel_radius", "abc"),
        ("cg_height", -0.1),
        ("steer_max", math.pi / 2 + 1e-6),
        ("steer_rate_max", 0.0),
        ("steer_time_constant", -0.05),
        ("max_wheel_torque", None),
    ],
)
def test_invalid_parameter_raises_value_error_naming_the_field(field, value):
    data = _default_dict()
    data[field] = value
    with pytest.raises(ValueError, match=field):
        VehicleParams.from_dict(data)


def test_layout_without_positive_static_loads_is_rejected_at_construction():
    # CG inside the span (10 > 0 > -0.05) but the rigid-body axle loads of the front axle come out
    # negative: such a vehicle cannot stand on its wheels and must not construct.
    with pytest.raises(ValueError, match="axle_x"):
        _with_axles((10.0, 9.9, -0.05))


def test_zero_cg_height_is_allowed():
    data = _default_dict()
    data["cg_height"] = 0.0
    assert VehicleParams.from_dict(data).cg_height == 0.0


def test_missing_and_unknown_keys_are_named():
    data = _default_dict()
    del data["yaw_inertia"]
    with pytest.raises(ValueError, match="yaw_inertia"):
        VehicleParams.from_dict(data)
    data = _default_dict()
    data["wheelbase"] = 7.1
    with pytest.raises(ValueError, match="wheelbase"):
        VehicleParams.from_dict(data)
    with pytest.raises(ValueError):
        VehicleParams.from_dict([1, 2, 3])


def test_from_yaml_bad_path_raises_value_error(tmp_path):
    with pytest.raises(ValueError, match="does_not_exist"):
        VehicleParams.from_yaml(tmp_path / "does_not_exist.yaml")
    with pytest.raises(ValueError):
        VehicleParams.from_yaml(tmp_path)  # a directory, not a file


def test_from_yaml_empty_and_malformed_files_raise_value_error(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(ValueError):
        VehicleParams.from_yaml(empty)
    malformed = tmp_path / "malformed.yaml"
    malformed.write_text("vehicle: {mass: [10000\n")
    with pytest.raises(ValueError):
        VehicleParams.from_yaml(malformed)


def test_params_are_frozen_and_axle_x_is_a_float_tuple():
    veh = _with_axles(np.array([2, -2]))
    assert veh.axle_x == (2.0, -2.0) and all(type(a) is float for a in veh.axle_x)
    with pytest.raises(dataclasses.FrozenInstanceError):
        veh.mass = 1.0  # type: ignore[misc]


def test_scaled_multiplies_only_the_named_fields():
    veh = VehicleParams.default()
    heavier = veh.scaled(mass=1.1, cornering_stiffness=0.9)
    assert heavier.mass == pytest.approx(11000.0)
    assert heavier.cornering_stiffness == pytest.approx(36000.0)
    unchanged = {f.name for f in dataclasses.fields(veh)} - {"mass", "cornering_stiffness"}
    assert all(getattr(heavier, n) == getattr(veh, n) for n in unchanged)
    assert veh.mass == 10000.0  # original untouched
    assert veh.scaled() == veh


@pytest.mark.parametrize("factors, field", [({"axle_x": 2.0}, "axle_x"), ({"wheelbase": 1.0}, "wheelbase"),
                                            ({"mass": -1.0}, "mass"), ({"steer_max": 1.5}, "steer_max")])
def test_scaled_rejects_bad_factors(factors, field):
    with pytest.raises(ValueError, match=field):
        VehicleParams.default().scaled(**factors)


def test_default_file_path_is_the_packaged_config():
    assert Path(default_vehicle_file()).name == "vehicle_4axle.yaml"
    assert Path(default_vehicle_file()).is_file()
