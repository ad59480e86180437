"""ament_python packaging for awoisv_ros (works with colcon and with pip)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "awoisv_ros"

# Every executable: (console name, module:function). `ros2 run awoisv_ros <name>` finds them in
# lib/awoisv_ros thanks to setup.cfg; pip users get them on PATH.
CONSOLE_SCRIPTS = [
    ("awoisv-model-study", "awoisv_ros.studies.cli:main"),
]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={"msg_bridge": ["*.dbc"], PACKAGE: ["data/*.npz", "data/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/config/scenarios", glob("config/scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="awoisv_ros maintainers",
    maintainer_email="maintainers@awoisv-ros.org",
    description="FT-LTVMPC path tracking for all-wheel omni-directional independent steering vehicles",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [f"{name} = {target}" for name, target in CONSOLE_SCRIPTS]},
)
