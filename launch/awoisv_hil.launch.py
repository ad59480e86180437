"""ROS 2 launch file of the awoisv_ros HIL system (for full ROS 2 installs with launch_ros).

    ros2 launch awoisv_ros awoisv_hil.launch.py scenario:=case3 controller:=ft-ltvmpc \
        time_mode:=sim can_interface:=socketcan can_channel:=vcan0 record:=true

Same nodes and parameter files as `awoisv-hil` (config/nodes.yaml, config/mpc.yaml). Unlike the
runner it does not stop at the end of the scenario or write the report: stop it with Ctrl-C
(the recorder closes the bag) and run `awoisv-report <bag_path>`. With can_interface:=virtual
the CAN bridge and the plant must share a process, so the launch file composes them then.
"""
import tempfile

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

ARGS = {
    "scenario": ("case3", "scenario name (config/scenarios) or YAML file"),
    "controller": ("ft-ltvmpc", "ltvmpc | t-ltvmpc | ft-ltvmpc | nmpc | cmpc"),
    "time_mode": ("sim", "sim (plant is the time master, lock-step) | realtime"),
    "duration": ("0.0", "report 'finished' after this scenario time in s (0: the scenario's stop rule)"),
    "can_interface": ("socketcan", "virtual | socketcan | udp_multicast"),
    "can_channel": ("vcan0", "socketcan device, virtual bus name or IPv4 multicast group"),
    "record": ("true", "start the recorder"),
    "bag_path": ("", "bag directory ('' = ./awoisv_<date>_<time>)"),
}


def _nodes(context):
    share = get_package_share_directory("awoisv_ros")
    files = [f"{share}/config/nodes.yaml", f"{share}/config/mpc.yaml"]
    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGS}
    sim = arg["time_mode"] == "sim"
    tracker = {"use_sim_time": sim}
    can = {"can_interface": arg["can_interface"], "can_channel": arg["can_channel"]}
    plant = {"use_sim_time": False, "scenario": arg["scenario"], "time_mode": arg["time_mode"],
             "min_odom_subscribers": 3 if arg["record"] == "true" else 2,
             "min_clock_subscribers": (5 if arg["record"] == "true" else 4) if sim else 0, **can}
    params = {
        "path_preprocessor": {**tracker, "scenario": arg["scenario"], "duration": float(arg["duration"])},
        "mpc_solver": {**tracker, "controller": arg["controller"]},
        "wheel_angles": tracker,
        "can_bridge": {**tracker, **can},
        "plant_simulator": plant,
        "recorder": {**tracker, "bag_path": arg["bag_path"],
                     "metadata": [f"scenario={arg['scenario']}", f"controller={arg['controller']}",
                                  f"duration={arg['duration']}", f"time_mode={arg['time_mode']}"]},
    }
    names = ["path_preprocessor", "mpc_solver", "wheel_angles"]
    if arg["record"] == "true":
        names.insert(0, "recorder")
    actions = [Node(package="awoisv_ros", executable=n, name=n, output="screen",
                    parameters=[*files, params[n]]) for n in names]
    if arg["can_interface"] == "virtual":
        # python-can's virtual bus is in-process: bridge and plant share one process, so their
        # overrides go in one params file keyed by node name (use_sim_time differs between them).
        per_node = tempfile.NamedTemporaryFile("w", suffix=".yaml", prefix="awoisv_can_plant_", delete=False)
        with per_node:
            yaml.safe_dump({n: {"ros__parameters": params[n]} for n in ("can_bridge", "plant_simulator")}, per_node)
        actions.append(Node(package="awoisv_ros", executable="awoisv_compose", output="screen",
                            arguments=["can_bridge", "plant_simulator"], parameters=[*files, per_node.name]))
    else:
        actions += [Node(package="awoisv_ros", executable=n, name=n, output="screen",
                         parameters=[*files, params[n]]) for n in ("can_bridge", "plant_simulator")]
    return actions


def generate_launch_description():
    return LaunchDescription([*(DeclareLaunchArgument(k, default_value=v, description=d)
                                for k, (v, d) in ARGS.items()),
                              OpaqueFunction(function=_nodes)])
