"""ament_python packaging for awoisv_ros (works with colcon and with pip).

The config files live once in git, under config/. colcon installs them into
share/awoisv_ros/config (data_files); every build also copies them into the Python package
(awoisv_ros/config in the build directory) so a pip-installed wheel carries them too.
awoisv_ros/resources.py finds them in either place (or in the source tree).
"""
import re
import shutil
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py

PACKAGE = "awoisv_ros"
HERE = Path(__file__).resolve().parent
CONFIG_FILES = sorted(glob("config/*.yaml") + glob("config/scenarios/*.yaml"))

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
    ("awoisv-compare", "awoisv_ros.compare:main"),
    ("awoisv-bag-reindex", "awoisv_ros.bag.recover:main"),
    ("awoisv-sim", "awoisv_ros.closed_loop.cli:main"),
    ("awoisv-cases", "awoisv_ros.closed_loop.cases:main"),
    ("awoisv-campaign", "awoisv_ros.closed_loop.campaign:main"),
    ("awoisv-bench", "awoisv_ros.closed_loop.bench:main"),
    ("awoisv-model-study", "awoisv_ros.studies.cli:main"),
    ("awoisv-tube-synthesis", "awoisv_ros.closed_loop.tube_synthesis:main"),
    ("awoisv-fault-campaign", "awoisv_ros.faults.campaign:main"),
]


def requirements(path="requirements.txt"):
    """Runtime dependencies: requirements.txt without comments (the one list)."""
    lines = (re.split(r"\s+#", line, maxsplit=1)[0].strip() for line in (HERE / path).read_text().splitlines())
    return [line for line in lines if line and not line.startswith(("#", "-"))]


class BuildPyWithConfig(build_py):
    """build_py that also puts config/ into the built package as awoisv_ros/config (wheel data)."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads the source tree's config/
        for name in CONFIG_FILES:
            target = Path(self.build_lib) / PACKAGE / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(HERE / name, target)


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
        ("share/" + PACKAGE + "/data", glob(PACKAGE + "/data/*.json")),
        ("share/" + PACKAGE + "/dbc", glob("msg_bridge/*.dbc")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
    ],
    cmdclass={"build_py": BuildPyWithConfig},
    python_requires=">=3.11",
    install_requires=requirements(),
    zip_safe=False,
    maintainer="awoisv_ros maintainers",
    maintainer_email="maintainers@awoisv-ros.org",
    description="FT-LTVMPC path tracking for all-wheel omni-directional independent steering vehicles",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{name} = {target}" for name, target in CONSOLE_SCRIPTS]},
)
