"""Bad configuration (issue 11 items 12, 13) fails at load with one ConfigError naming the file and
the key: broken or binary files, missing structure, unknown keys, wrong types (no str -> float,
no bool as a number), non-finite values and values outside their physical range; unwritable
output directories fail before a run starts."""
import dataclasses
import math

import pytest
import yaml

from awoisv_ros.config_check import ConfigError, read_yaml
from awoisv_ros.control.config import MpcConfig, default_mpc_file
from awoisv_ros.frenet import ReferencePath, load_scenario
from awoisv_ros.sim.config import PlantConfig
from awoisv_ros.vehicle import VehicleParams, default_vehicle_file


def _mpc_file(tmp_path, **changes):
    data = yaml.safe_load(default_mpc_file().read_text())
    data["mpc_solver"]["ros__parameters"].update(changes)
    path = tmp_path / "mpc.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _vehicle_file(tmp_path, **changes):
    data = yaml.safe_load(default_vehicle_file().read_text())
    data["vehicle"].update(changes)
    path = tmp_path / "vehicle.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("content, reason", [
    (b"mpc_solver:\n  ros__parameters:\n    horizon: [20\n", "YAML syntax error at line"),
    (b"\x00\x01\x02binary\xff", "binary file"),
    (b"mpc_solver: {}\n\xe9t\xe9: 1\n", "not UTF-8"),
])
def test_broken_files_name_the_file(tmp_path, content, reason):
    path = tmp_path / "broken.yaml"
    path.write_bytes(content)
    for load in (MpcConfig.from_yaml, VehicleParams.from_yaml, PlantConfig.from_yaml, load_scenario):
        with pytest.raises(ConfigError, match=reason) as err:
            load(path)
        assert err.value.file == str(path) and str(path) in str(err.value)


def test_missing_file_and_directory_name_the_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        read_yaml(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="is a directory"):
        read_yaml(tmp_path)


def test_mpc_file_without_ros_parameters_is_refused(tmp_path):
    path = tmp_path / "mpc.yaml"
    path.write_text("mpc_solver:\n  horizon: 20\n")
    with pytest.raises(ConfigError, match="ros__parameters") as err:
        MpcConfig.from_yaml(path)
    assert err.value.file == str(path) and err.value.key == "mpc_solver"


@pytest.mark.parametrize("key, value, reason", [
    ("osqp_max_iter", 0, r"outside \[1, 1e\+06\] iterations"),
    ("osqp_max_iter", 400.0, "must be an integer"),
    ("control_period", math.inf, "must be finite"),
    ("control_period", "0.02", "must be a number, got str"),
    ("horizon", True, "must be an integer, got bool"),
    ("mpc_period", 1e6, r"outside \[0.001, 5\] s"),
    ("safe_deceleration", 0.0, r"outside \(0, 10\] m/s\^2"),
    ("q_diag", [0.0, 10.0, "11.7", 0.0, 0.0], r"q_diag\[2\]: must be a number"),
    ("k_e", [0.0] * 9, "need a list of 10 numbers"),
    ("osqp_eps_abs", math.nan, "must be finite"),
    ("controller", 3, "must be a string"),
    ("osqp_max_itr", 400, "unknown controller parameter"),
])
def test_controller_values_are_checked_with_file_and_key(tmp_path, key, value, reason):
    path = _mpc_file(tmp_path, **{key: value})
    with pytest.raises(ConfigError, match=reason) as err:
        MpcConfig.from_yaml(path)
    assert err.value.file == str(path)
    assert key.split("[")[0] in str(err.value)


def test_default_configurations_load_unchanged():
    cfg = MpcConfig.from_yaml()
    assert cfg == MpcConfig() and type(cfg.horizon) is int and type(cfg.control_period) is float
    assert VehicleParams.default().mass == 10000.0
    assert PlantConfig.from_yaml() == PlantConfig()


@pytest.mark.parametrize("key, value, reason", [
    ("mass", "1e4", "must be a number, got str"),
    ("mass", True, "must be a number, got bool"),
    ("mass", 1e308, r"outside \[10, 1e\+06\] kg"),
    ("track", 1e-9, r"outside \[0.2, 10\] m"),
    ("cornering_stiffness", math.inf, "must be finite"),
    ("axle_x", [3.55, "1.75", -1.75, -3.55], r"axle_x\[1\]: must be a number"),
    ("axle_x", "3.55, -3.55", "must be a list"),
    ("friction_coefficient", 50.0, r"outside \[0.01, 3\] -"),
])
def test_vehicle_values_are_checked_with_file_and_key(tmp_path, key, value, reason):
    path = _vehicle_file(tmp_path, **{key: value})
    with pytest.raises(ConfigError, match=reason) as err:
        VehicleParams.from_yaml(path)
    assert err.value.file == str(path) and key in str(err.value)


def test_vehicle_unknown_key_is_reported_with_the_file(tmp_path):
    path = _vehicle_file(tmp_path, wheelbase=7.1)
    with pytest.raises(ConfigError, match="unknown vehicle parameter.*wheelbase") as err:
        VehicleParams.from_yaml(path)
    assert err.value.file == str(path)


@pytest.mark.parametrize("key, value, reason", [
    ("mass_scale", "1.08", "must be a number, got str"),
    ("seed", 1.5, "must be an integer"),
    ("seed", True, "must be an integer, got bool"),
    ("dt", 0.0, r"outside \[1e-05, 0.002\] s"),
    ("noise_position", -0.1, "outside"),
    ("load_transfer", 1, "must be true or false"),
    ("tire_model", "pacejka", "must be one of"),
    ("mass_scal", 1.0, "unknown plant parameter"),
])
def test_plant_values_are_checked_with_file_and_key(tmp_path, key, value, reason):
    path = tmp_path / "plant.yaml"
    path.write_text(yaml.safe_dump({"plant": {key: value}}))
    with pytest.raises(ConfigError, match=reason) as err:
        PlantConfig.from_yaml(path)
    assert err.value.file == str(path)


def _scenario(tmp_path, **changes):
    data = {"name": "t", "ds": 0.05, "speed": 3.0, "segments": [{"type": "straight", "length": 50.0}]}
    data.update(changes)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("changes, reason", [
    ({"segments": [{"type": "arc", "radius": 1e-6, "angle_deg": 90.0}]}, r"segments\[0\]: \|kappa\| up to 1e\+06"),
    ({"segments": [{"type": "clothoid", "length": 10.0, "kappa_start": 0.0, "kappa_end": 1e6}]}, "exceeds 10 1/m"),
    ({"segments": [{"type": "straight", "length": 1e6}]}, "total length 1e\\+06 m exceeds 100000 m"),
    ({"ds": 1e-7}, r"ds: 1e-07 is outside \[0.001, 10\] m"),
    ({"ds": "0.05"}, "ds: must be a number, got str"),
    ({"speed": "3"}, "speed: must be a number, got str"),
    ({"speed": True}, "speed: must be a number, got bool"),
    ({"ds": 0.001, "segments": [{"type": "straight", "length": 9000.0}]}, "table nodes"),
    ({"bogus": 1}, "unknown key"),
])
def test_scenario_sizes_and_ranges_are_bounded(tmp_path, changes, reason):
    path = _scenario(tmp_path, **changes)
    with pytest.raises(ConfigError, match=reason) as err:
        load_scenario(path)
    assert err.value.file == str(path)


def test_path_from_points_with_a_kink_is_refused():
    with pytest.raises(ValueError, match="kappa"):
        ReferencePath(s=[0.0, 1e-3, 2e-3], x=[0.0, 1e-3, 2e-3], y=[0.0] * 3, psi=[0.0] * 3, kappa=[0.0, 1e6, 0.0])


def test_sim_cli_refuses_an_unwritable_out_before_simulating(tmp_path, monkeypatch, capsys):
    from awoisv_ros.closed_loop import cli

    def no_run(*args, **kwargs):
        raise AssertionError("the simulation must not start")
    monkeypatch.setattr(cli, "simulate", no_run)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--scenario", "case1", "--out", str(blocker / "run"), "--quiet"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "--out" in err and "cannot write into" in err and "Traceback" not in err


def test_config_error_carries_file_key_and_reason():
    err = ConfigError("a.yaml", "mpc_solver.horizon", "must be an integer")
    assert str(err) == "a.yaml: mpc_solver.horizon: must be an integer" and isinstance(err, ValueError)
    assert str(ConfigError(None, "mass", "x").in_file("v.yaml")) == "v.yaml: mass: x"
    assert dataclasses.is_dataclass(MpcConfig)
