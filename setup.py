"""ament_python packaging for awoisv_ros (works with colcon and with pip)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "awoisv_ros"

# Every executable: (console name, module:function). `ros2 run awoisv_ros <name>` finds them in
# lib/awoisv_ros thanks to setup.cfg; pip users get them on PATH.
CONSOLE_SCRIPTS = [
    # ROS 2 nodes (ros2 run awoisv_ros <node>)
    ("path_preprocessor", "awoisv_ros.nodes.path_preprocessor:main"),
    ("mpc_solver", "awoisv_ros.nodes.mpc_solver:main"),
    ("wheel_angles", "awoisv_ros.nodes.wheel_angles:main"),
    ("can_bridge", "awoisv_ros.nodes.can_bridge:main"),
    ("plant_simulator", "awoisv_ros.nodes.plant_simulator:main"),
    ("recorder", "awoisv_ros.nodes.recorder:main"),
    ("awoisv_compose", "awoisv_ros.nodes.runtime:compose_main"),
    # tools
    ("awoisv-hil", "awoisv_ros.hil.runner:main"),
    ("awoisv-report", "awoisv_ros.bag.report:main"),
    ("awoisv-bag-reindex", "awoisv_ros.bag.recover:main"),
    ("awoisv-sim", "awoisv_ros.closed_loop.cli:main"),
    ("awoisv-cases", "awoisv_ros.closed_loop.cases:main"),
    ("awoisv-bench", "awoisv_ros.closed_loop.bench:main"),
    ("awoisv-model-study", "awoisv_ros.studies.cli:main"),
    ("awoisv-tube-synthesis", "awoisv_ros.closed_loop.tube_synthesis:main"),
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "benchmarks", "benchmarks.*"]),
    package_data={"msg_bridge": ["*.dbc"], PACKAGE: ["data/*.npz", "data/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/config/scenarios", glob("config/scenarios/*.yaml")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="awoisv_ros maintainers",
    maintainer_email="maintainers@awoisv-ros.org",
    description="FT-LTVMPC path tracking for all-wheel omni-directional independent steering vehicles",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{name} = {target}" for name, target in CONSOLE_SCRIPTS]},
)
