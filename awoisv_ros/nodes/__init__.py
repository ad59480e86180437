"""ROS 2 nodes of awoisv_ros (rclpy). Each node module has a `main` console entry point and a
node class that can also be composed with others in one process (awoisv_ros.nodes.compose).
Topics and QoS: awoisv_ros.nodes.qos; parameters: config/nodes.yaml and config/mpc.yaml."""
import os as _os
import signal as _signal
import sys as _sys

_ENTRY_SCRIPTS = {"path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge", "plant_simulator",
                  "recorder", "awoisv_compose"}


class _EarlyStop:
    """Records SIGINT/SIGTERM that arrive while a node process still imports (runtime.spin takes it over)."""

    signum = 0

    def __call__(self, signum, frame) -> None:
        self.signum = signum


def _is_node_process() -> bool:
    argv = getattr(_sys, "orig_argv", [])
    if "-m" in argv:
        module = argv[argv.index("-m") + 1:][:1]
        return bool(module) and module[0].startswith("awoisv_ros.nodes.")
    return len(argv) > 1 and _os.path.basename(argv[1]) in _ENTRY_SCRIPTS


early_stop = _EarlyStop()
if _is_node_process():  # only when this process is a node: importers keep their own handlers
    for _sig in (_signal.SIGINT, _signal.SIGTERM):
        _signal.signal(_sig, early_stop)

from .runtime import NODE_CLASSES, node_class  # noqa: E402

__all__ = ["NODE_CLASSES", "node_class"]
