"""Bad ROS parameters (issue 11 item 12): the params files are checked before any node starts
(file and node.key named), nodes refuse undeclared and out-of-range parameters with one line and
exit code 2, an unwritable bag_path or --out is a clear error."""
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.config_check import ConfigError  # noqa: E402
from awoisv_ros.hil import runner  # noqa: E402
from awoisv_ros.nodes.params import check_params_files, mpc_file, nodes_file  # noqa: E402
from awoisv_ros.nodes.recorder import RecorderNode  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _nodes_file(tmp_path, node, **changes):
    data = yaml.safe_load(nodes_file().read_text())
    data[node]["ros__parameters"].update(changes)
    path = tmp_path / "nodes.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_packaged_params_files_pass():
    merged = check_params_files([nodes_file(), mpc_file()])
    assert merged["mpc_solver"]["horizon"] == 20 and merged["recorder"]["flush_period"] == 0.5


@pytest.mark.parametrize("node, changes, key, reason", [
    ("recorder", {"flush_priod": 0.5}, "recorder.flush_priod", "unknown parameter"),
    ("path_preprocessor", {"mpc_period": 1e6}, "path_preprocessor.mpc_period", r"outside \[0.001, 5\] s"),
    ("path_preprocessor", {"control_period": 1}, "path_preprocessor.control_period", "must be a float"),
    ("path_preprocessor", {"speed": "3.0"}, "path_preprocessor.speed", "must be a float"),
    ("mpc_solver", {"osqp_max_iter": 0}, "mpc_solver.osqp_max_iter", "outside"),
    ("mpc_solver", {"control_period": float("inf")}, "mpc_solver.control_period", "must be finite"),
    ("plant_simulator", {"wait_for_recorder": 1}, "plant_simulator.wait_for_recorder", "true or false"),
    # shared physical ranges (params.COMMON_LIMITS)
    ("wheel_angles", {"control_period": 1e6}, "wheel_angles.control_period", r"outside \[0.001, 1\] s"),
    ("can_bridge", {"diagnostics_period": 1e-9}, "can_bridge.diagnostics_period", r"outside \[0.01, 60\] s"),
    ("plant_simulator", {"speed": 1e4}, "plant_simulator.speed", r"outside \[0, 20\] m/s"),
    ("plant_simulator", {"speed_kp": 1e9}, "plant_simulator.speed_kp", "outside"),
    ("mpc_solver", {"accel_limit": 50.0}, "mpc_solver.accel_limit", r"outside \(0, 10\] m/s\^2"),
])
def test_params_file_values_are_checked_before_a_run(tmp_path, node, changes, key, reason):
    path = _nodes_file(tmp_path, node, **changes)
    with pytest.raises(ConfigError, match=reason) as err:
        check_params_files([path, mpc_file()])
    assert err.value.key == key and str(path) in str(err.value)


@pytest.mark.parametrize("text, reason", [
    ("recorder:\n  bag_path: x\n", "ros__parameters"),
    ("recordr:\n  ros__parameters: {}\n", "unknown node"),
    ("recorder:\n  ros__parameters: [1\n", "YAML syntax error"),
    ("", "expected a mapping"),
])
def test_params_file_structure_is_checked(tmp_path, text, reason):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=reason):
        check_params_files([path])


def test_a_bad_vehicle_file_named_by_a_node_is_refused(tmp_path):
    vehicle = tmp_path / "vehicle.yaml"
    vehicle.write_text("vehicle: {mass: '1e4'}\n")
    path = _nodes_file(tmp_path, "wheel_angles", vehicle_file=str(vehicle))
    with pytest.raises(ConfigError, match="vehicle"):
        check_params_files([path])


def test_hil_run_with_bad_parameters_fails_before_any_node_starts(tmp_path):
    opts = runner.HilOptions(out=str(tmp_path), can="inprocess", node_params={"mpc_solver": {"osqp_max_iter": 0}})
    with pytest.raises(ConfigError, match="mpc_solver.osqp_max_iter"):
        runner.run_hil(opts, log=lambda *_: None)
    run_dirs = list(tmp_path.iterdir())
    assert len(run_dirs) == 1 and not (run_dirs[0] / "logs").exists()   # no process was started


def test_hil_cli_with_an_unwritable_out_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert runner.main(["--can", "inprocess", "--out", str(blocker / "runs")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "cannot create the run directory" in err[0]


def test_recorder_refuses_undeclared_out_of_range_and_unwritable(ros, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    cases = [([Parameter("flush_priod", value=0.5)], "unknown parameter.*flush_priod"),
             ([Parameter("flush_period", value=0.0)], "flush_period"),
             ([Parameter("bag_path", value=str(blocker / "bag"))], "recorder.bag_path.*cannot create bag")]
    for overrides, reason in cases:
        with pytest.raises(ConfigError, match=reason):
            RecorderNode(context=ros.context, parameter_overrides=overrides)


def test_node_process_with_a_bad_params_file_exits_2_with_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("recorder:\n  ros__parameters:\n    bag_path: %s\n    flush_period: 100.0\n" % (tmp_path / "bag"))
    out = subprocess.run([sys.executable, "-m", "awoisv_ros.nodes.recorder", "--ros-args", "--params-file",
                          str(path)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and "flush_period" in out.stderr and str(path) in out.stderr
    assert not (tmp_path / "bag").exists()


@pytest.mark.parametrize("content, reason", [
    (b"recorder:\n  ros__parameters: [1\n", "YAML syntax error"),          # rcl's parser: bare RCLError before
    (b"recorder:\n  bag_path: x\n", "ros__parameters"),
    (b"\x00\x01\xff binary", "binary file"),
])
def test_node_process_with_a_broken_params_file_exits_2_with_one_line(tmp_path, content, reason):
    path = tmp_path / "broken.yaml"
    path.write_bytes(content)
    out = subprocess.run([sys.executable, "-m", "awoisv_ros.nodes.recorder", "--ros-args", "--params-file",
                          str(path)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and reason in lines[0] and str(path) in lines[0], out.stderr
