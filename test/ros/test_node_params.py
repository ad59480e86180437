"""config/nodes.yaml and config/mpc.yaml match the parameter tables the nodes declare."""
import math
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")

from awoisv_ros.control import MpcConfig  # noqa: E402
from awoisv_ros.nodes import can_bridge, mpc_solver, path_preprocessor, plant_simulator, recorder, wheel_angles  # noqa: E402
from awoisv_ros.nodes.faults import FAULT_PARAMS  # noqa: E402
from awoisv_ros.nodes.params import mpc_file, nodes_file  # noqa: E402
from awoisv_ros.nodes.qos import TOPICS  # noqa: E402

TABLES = {"path_preprocessor": path_preprocessor.PARAMS, "mpc_solver": mpc_solver.NODE_PARAMS,
          "wheel_angles": wheel_angles.PARAMS, "can_bridge": can_bridge.PARAMS,
          "plant_simulator": plant_simulator.PARAMS, "recorder": recorder.PARAMS}
ALL_NODES = "/**"   # the fault-injection parameters every node declares (awoisv_ros/nodes/faults.py)
ROOT = Path(__file__).resolve().parents[2]


def _same_type(value, default) -> bool:
    if isinstance(default, (list, tuple)):
        return isinstance(value, list) and all(type(v) is type(default[0]) for v in value)
    return type(value) is type(default)


def test_nodes_yaml_lists_every_declared_parameter_with_its_type():
    data = yaml.safe_load(nodes_file().read_text())
    assert set(data) == set(TABLES) | {ALL_NODES}
    for node, params in {**TABLES, ALL_NODES: FAULT_PARAMS}.items():
        values = data[node]["ros__parameters"]
        assert set(values) == {p.name for p in params}, node
        for p in params:
            assert _same_type(values[p.name], p.default), f"{node}.{p.name}: {values[p.name]!r}"
            assert p.check is None or p.check(values[p.name]), f"{node}.{p.name} violates {p.rule}"


def test_nodes_yaml_comments_give_a_unit_for_every_parameter():
    lines = nodes_file().read_text().splitlines()
    for params in (*TABLES.values(), FAULT_PARAMS):
        for p in params:
            text = "\n".join(lines)
            assert f"[{p.unit}]" in text and p.unit, p.name


def test_mpc_yaml_sets_only_declared_controller_parameters_with_their_types():
    values = yaml.safe_load(mpc_file().read_text())["mpc_solver"]["ros__parameters"]
    declared = {p.name: p for p in mpc_solver.controller_params()}
    assert set(values) <= set(declared)
    for name, value in values.items():
        assert _same_type(value, declared[name].default), f"{name}: {value!r}"
    MpcConfig.from_dict(values)  # and the core accepts them


def test_recorder_default_topics_are_the_topic_table():
    assert list(recorder.PARAMS[[p.name for p in recorder.PARAMS].index("topics")].default) == list(TOPICS)
    assert all(t.startswith("/") for t in TOPICS)


def test_high_rate_topics_are_best_effort_depth_one_and_the_path_is_latched():
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    for name in ("/odom", "/awoisv/steer_cmd", "/awoisv/wheel_cmd", "/awoisv/reference_horizon"):
        q = TOPICS[name].qos
        assert (q.reliability, q.depth) == (ReliabilityPolicy.BEST_EFFORT, 1)
    q = TOPICS["/awoisv/reference_path"].qos
    assert (q.reliability, q.durability) == (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)


def test_angle_limit_default_is_the_steering_range():
    limit = next(p for p in wheel_angles.PARAMS if p.name == "angle_limit")
    assert limit.default == pytest.approx(math.pi / 2)
    assert not limit.check(math.pi / 2 + 0.01)


def test_launch_file_compiles():
    path = ROOT / "launch" / "awoisv_hil.launch.py"
    compile(path.read_text(), str(path), "exec")
