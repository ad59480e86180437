"""Process entry points: run one node (console scripts) or several in one executor (composition).

Composed nodes hand their topics to each other in-process (intra_process.py); every message is
still published on DDS for the other processes.

SIGINT and SIGTERM at any moment (start-up, spin, shut-down) only set a stop request
(`StopRequest`, installed before rclpy is initialised; rclpy's own handlers are off): nodes are
never created on a context a signal has already invalidated. A request during start-up lets the
node being created finish and skips the rest; the spin loop ends within one 0.1 s slice. Every
created node's `close()` then releases its resources (CAN bus, bag, simulation thread) before the
node is destroyed, so a stopped process exits 0, with no traceback, no half-written bag and no
open socket. A bad parameter or configuration ends the process with exit code 2 and a message
naming it.
Once every node is constructed the process logs `ready: <nodes>` (INFO), the start-up signal the
install tests wait for. `-h`/`--help` before `--ros-args` prints the parameters and exits 0.
"""
from __future__ import annotations

import importlib
import os
import signal
import sys
from pathlib import Path

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from . import intra_process, qos
from .hot_path import freeze_startup_objects
from .params import check_params_files, params_file_args

NODE_CLASSES = {
    "path_preprocessor": "awoisv_ros.nodes.path_preprocessor:PathPreprocessorNode",
    "mpc_solver": "awoisv_ros.nodes.mpc_solver:MpcSolverNode",
    "wheel_angles": "awoisv_ros.nodes.wheel_angles:WheelAnglesNode",
    "can_bridge": "awoisv_ros.nodes.can_bridge:CanBridgeNode",
    "plant_simulator": "awoisv_ros.nodes.plant_simulator:PlantSimulatorNode",
    "recorder": "awoisv_ros.nodes.recorder:RecorderNode",
}


def make_executor():
    """rclpy's EventsExecutor (C++ event queue, far less per-callback overhead than the Python
    wait-set executors) when AWOISV_EXECUTOR is unset or 'events'; 'single' selects the
    SingleThreadedExecutor."""
    choice = os.environ.get("AWOISV_EXECUTOR", "events")
    if choice == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if choice == "single":
        return SingleThreadedExecutor()
    raise ValueError(f"AWOISV_EXECUTOR: 'events' or 'single', got {choice!r}")


def node_class(name: str):
    if name not in NODE_CLASSES:
        raise ValueError(f"unknown node {name!r}; choose from {', '.join(NODE_CLASSES)}")
    module, cls = NODE_CLASSES[name].split(":")
    return getattr(importlib.import_module(module), cls)


class StopRequest:
    """SIGINT/SIGTERM handler that only records the signal (safe at any point of start-up)."""

    def __init__(self):
        self.signum = 0

    def __call__(self, signum, frame) -> None:
        self.signum = signum

    def __bool__(self) -> bool:
        return bool(self.signum)

    def install(self) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self)


def spin(names, args=None) -> int:
    """Create the named nodes in one process, spin them on one executor until SIGINT/SIGTERM."""
    from . import early_stop  # a signal that arrived while the node's modules were imported
    stop = StopRequest()
    stop.install()
    stop.signum = stop.signum or early_stop.signum
    if stop:
        return 0
    nodes = []
    code = 0
    try:
        files = params_file_args(sys.argv if args is None else args)
        if files:   # our checks first: rcl's own parser reports a broken file as a bare RCLError
            check_params_files(files)
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        intra_process.configure(names, qos.TOPICS.values())
        for name in names:
            if stop:
                break
            nodes.append(node_class(name)())
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        if nodes and not stop:
            nodes[0].get_logger().info(f"ready: {' + '.join(names)}")
        freeze_startup_objects()   # shorter GC pauses in the 50 Hz loop (nodes/hot_path.py)
        while not stop and rclpy.ok():  # spin_once slices let Python run the signal handler
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as exc:  # bad parameters or configuration: say which
        print(f"{' + '.join(names)}: {exc}", file=sys.stderr)
        code = 2
    except RCLError as exc:   # rcl refused the command line (arguments, params file): one line
        print(f"{' + '.join(names)}: {' '.join(str(exc).split())}", file=sys.stderr)
        code = 2
    finally:
        for node in reversed(nodes):
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def _wants_help(argv) -> bool:
    """-h / --help among the arguments before --ros-args."""
    split = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return any(a in ("-h", "--help") for a in argv[1:split])


def node_help(name: str) -> str:
    """--help text of a node: its parameter table (module PARAMS, or the module's node_help())."""
    module = importlib.import_module(NODE_CLASSES[name].split(":")[0])
    custom = getattr(module, "node_help", None)
    if custom is not None:
        return custom()
    from .params import help_text
    return help_text(name, module.PARAMS)


def main_for(name: str):
    """Console-script entry point of one node."""
    def main(args=None) -> int:
        argv = sys.argv if args is None else args
        if _wants_help(argv):
            print(node_help(name))
            return 0
        return spin([name], argv)
    main.__name__ = f"main_{name}"
    return main


def compose_main(argv=None) -> int:
    """`python -m awoisv_ros.nodes.compose NODE [NODE...] [--ros-args ...]`: nodes in one process."""
    argv = sys.argv if argv is None else argv
    split = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    names = argv[1:split]
    usage = (f"usage: {Path(argv[0]).name} [-h] NODE [NODE...] [--ros-args ...]\n\n"
             f"Run several awoisv_ros nodes in one process (one executor, intra-process topics).\n"
             f"nodes: {', '.join(NODE_CLASSES)}; `NODE --help` lists a node's parameters.")
    if _wants_help(argv):
        print(usage)
        return 0
    if not names:
        print(usage, file=sys.stderr)
        return 2
    return spin(names, [argv[0], *argv[split:]])
