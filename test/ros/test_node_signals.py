"""SIGINT/SIGTERM during a node's start-up (issue 11 item 11): right after spawn and in the middle
of its start-up (mpc_solver and path_preprocessor log their line before their subscriptions are
created, where a signal used to raise RCLError 'context is invalid'), the process exits 0 with no
traceback and the recorder's bag is complete (the HIL tests stop spinning nodes the same way). The signal
points are found by waiting on the process's output lines, not by sleeping. Also: a 50k-pose
Path does not make path_preprocessor fail at shutdown (item 14)."""
import os
import signal
import sys
import time

import pytest

pytestmark = pytest.mark.skipif(os.environ.get("AWOISV_PRIVATE_NETNS") != "1",
                                reason="multi-process ROS test: needs a private network namespace")

pytest.importorskip("rclpy")

from process_lines import LineProcess  # noqa: E402

from awoisv_ros.hil.isolation import ros_env  # noqa: E402

DOMAIN_ID = 92
LINE_TIMEOUT = 60.0   # s, only a bound for a broken start-up: the tests wait on lines


class NodeProcess(LineProcess):
    """A node in its own process."""

    def __init__(self, module: str, *params: str, domain: int = DOMAIN_ID):
        argv = [sys.executable, "-m", f"awoisv_ros.nodes.{module}", "--ros-args"]
        for p in params:
            argv += ["-p", p]
        super().__init__(argv, env=ros_env(domain), timeout=LINE_TIMEOUT)

    def finish(self, sig) -> tuple[int, str]:
        self.popen.send_signal(sig)
        return self.rest()


NODES = {   # node -> (parameters, its start-up line: logged before its subscriptions exist or at the end)
    "mpc_solver": ((), "controller "),
    "path_preprocessor": ((), "reference path:"),
    "can_bridge": (("can_interface:=virtual",), "CAN virtual"),
}


@pytest.mark.parametrize("node", sorted(NODES))
def test_signal_at_any_point_of_start_up_gives_a_clean_exit(node):
    params, startup_line = NODES[node]
    # right after spawn: before Python runs the node's handler the default SIGTERM action ends it
    code, out = NodeProcess(node, *params).finish(signal.SIGTERM)
    assert code in (0, -signal.SIGTERM) and "Traceback" not in out, out
    for sig in (signal.SIGINT, signal.SIGTERM):   # in the middle of start-up (can_bridge: at its end)
        proc = NodeProcess(node, *params)
        proc.wait_line(startup_line)
        code, out = proc.finish(sig)
        assert code == 0 and "Traceback" not in out and "Error" not in out, out


def test_recorder_interrupted_in_start_up_leaves_a_complete_bag(tmp_path):
    from awoisv_ros.bag.reader import read_run

    for k, sig in enumerate((signal.SIGINT, signal.SIGTERM)):
        bag = tmp_path / f"bag{k}"
        proc = NodeProcess("recorder", f"bag_path:={bag}")
        proc.wait_line("recording ")
        code, out = proc.finish(sig)
        assert code == 0 and "Traceback" not in out, out
        assert "bag closed" in out and (bag / "metadata.yaml").is_file()
        read_run(str(bag))                       # opens: footer and metadata written


def test_a_50k_pose_path_is_refused_and_shutdown_stays_clean(tmp_path):
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg
    from rclpy.signals import SignalHandlerOptions

    from awoisv_ros.nodes import qos

    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    context = rclpy.Context()
    rclpy.init(args=[], context=context, domain_id=DOMAIN_ID + 1, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("big_path", context=context)
        pub = qos.publisher(node, qos.PATH_INPUT)
        proc = NodeProcess("path_preprocessor", "path_source:=topic", domain=DOMAIN_ID + 1)
        deadline = time.monotonic() + LINE_TIMEOUT
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        msg = PathMsg()
        msg.header.frame_id = "odom"
        for i in range(50_000):
            pose = PoseStamped()
            pose.pose.position.x = 0.01 * i
            msg.poses.append(pose)
        pub.publish(msg)
        proc.wait_line("max_path_poses")
        code, out = proc.finish(signal.SIGINT)
        assert code == 0 and "Traceback" not in out, out
    finally:
        rclpy.try_shutdown(context=context)
