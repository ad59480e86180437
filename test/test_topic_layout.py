"""The shared reference_horizon field names: one source for the nodes and the bag reader,
importable without rclpy."""
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import pytest

from awoisv_ros.control.layout import STATE_NAMES
from awoisv_ros.control.types import MeasuredState
from awoisv_ros.topic_layout import FRENET_STATE_FIELDS, HORIZON_JOINTS

ROOT = Path(__file__).resolve().parents[1]


def test_the_measured_state_fields_are_the_controller_state_then_the_speed():
    assert FRENET_STATE_FIELDS == STATE_NAMES + ("v",)
    state = MeasuredState(*range(1, 7))
    assert [getattr(state, name) for name in FRENET_STATE_FIELDS] == [1, 2, 3, 4, 5, 6]
    assert len(set(HORIZON_JOINTS)) == len(HORIZON_JOINTS)


# as test_closed_loop_cli's start-up check: after the import, no ROS module is loaded
_NO_ROS = """
import sys
from pathlib import Path
import awoisv_ros
assert Path(awoisv_ros.__file__).resolve().is_relative_to(Path.cwd()), awoisv_ros.__file__
import awoisv_ros.bag.reader
from awoisv_ros.bag.reader import FRENET_STATE_FIELDS
from awoisv_ros.topic_layout import FRENET_STATE_FIELDS as shared
assert FRENET_STATE_FIELDS is shared
def is_ros(top):
    return top.startswith(("rcl", "rosidl", "rmw", "ament")) or top.endswith(("_msgs", "_interfaces"))
print(",".join(sorted({m.split(".")[0] for m in sys.modules if is_ros(m.split(".")[0])})) or "ok")
"""


def test_the_bag_reader_uses_the_shared_layout_without_rclpy():
    out = subprocess.run([sys.executable, "-c", _NO_ROS], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_the_nodes_write_and_read_the_same_layout():
    cv = pytest.importorskip("awoisv_ros.nodes.conversions")
    assert cv.HORIZON_JOINTS is HORIZON_JOINTS and cv.FRENET_STATE_FIELDS is FRENET_STATE_FIELDS
    # HorizonData is built by field name from the message's columns: its arrays carry the joints' names
    assert {f.name for f in fields(cv.HorizonData)} >= set(HORIZON_JOINTS)
