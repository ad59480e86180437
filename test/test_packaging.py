"""Packaging metadata: package.xml, setup.py and requirements.txt agree with what the code imports.

The installs themselves (colcon workspace, pip into a fresh venv) are tested in test/install/."""
import ast
import importlib.metadata
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PACKAGE = "awoisv_ros"
ROS_EXEC_DEPENDS = {"rclpy", "std_msgs", "geometry_msgs", "nav_msgs", "sensor_msgs", "diagnostic_msgs",
                    "rosgraph_msgs"}
CODE_DIRS = ("awoisv_ros", "msg_bridge", "launch")
OWN = {"awoisv_ros", "msg_bridge"}
# ROS packages not on PyPI (the launch file's imports): declared in package.xml, not in requirements.txt
ROS_ONLY = {"launch", "launch_ros"}


def _console_scripts() -> list[str]:
    """Names in setup.py's CONSOLE_SCRIPTS, read with ast (setup() is not executed)."""
    tree = ast.parse((REPO / "setup.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "CONSOLE_SCRIPTS" for t in node.targets):
            return [name for name, _target in ast.literal_eval(node.value)]
    raise AssertionError("setup.py defines no CONSOLE_SCRIPTS")


def test_package_xml_is_format_3_with_ros_exec_depends():
    root = ET.parse(REPO / "package.xml").getroot()
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name") == PACKAGE
    maintainers = root.findall("maintainer")
    assert maintainers and all((m.text or "").strip() for m in maintainers)
    for m in maintainers:
        assert re.fullmatch(r"[^@\s]+@[^@\s]+\.[A-Za-z]{2,}", m.get("email", "")), m.get("email")
    assert (root.findtext("license") or "").strip()
    assert ROS_EXEC_DEPENDS <= {e.text.strip() for e in root.findall("exec_depend")}
    assert root.find("export/build_type").text == "ament_python"


def test_setup_py_version_matches_package_xml():
    version = ET.parse(REPO / "package.xml").getroot().findtext("version")
    tree = ast.parse((REPO / "setup.py").read_text())
    kwargs = {kw.arg: kw.value for node in ast.walk(tree) if isinstance(node, ast.Call)
              and getattr(node.func, "id", None) == "setup" for kw in node.keywords}
    assert ast.literal_eval(kwargs["version"]) == version
    assert _console_scripts()


def _imported_top_level_modules() -> set[str]:
    names = set()
    for d in CODE_DIRS:
        for path in (REPO / d).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    names |= {a.name.split(".")[0] for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - OWN - {"__future__"}


def _requirement_names(path="requirements.txt") -> set[str]:
    names = set()
    for line in (REPO / path).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line and not line.startswith("-"):
            names.add(re.split(r"[\[<>=!~ ;]", line, maxsplit=1)[0].lower().replace("_", "-"))
    return names


def test_package_xml_declares_every_ros_package_the_code_imports():
    dists = importlib.metadata.packages_distributions()
    imported = _imported_top_level_modules()
    ros = {m for m in imported if any(d.startswith("ros-") for d in dists.get(m, []))} | (imported & ROS_ONLY)
    assert {"rclpy", "trajectory_msgs", "builtin_interfaces", "rcl_interfaces", "ament_index_python",
            "launch", "launch_ros"} <= ros   # the scan sees them
    declared = {e.text.strip() for e in ET.parse(REPO / "package.xml").getroot().findall("exec_depend")}
    assert ros - declared == set()


def test_requirements_txt_covers_every_third_party_import():
    dists = importlib.metadata.packages_distributions()
    imported = _imported_top_level_modules() - ROS_ONLY
    required = _requirement_names()
    missing = {}
    for module in imported:
        names = {d.lower().replace("_", "-") for d in dists.get(module, [])}
        if any(n.startswith("ros-") for n in names):
            continue   # message and client packages come with ros-jazzy-rclpy / -common-interfaces
        if not names & required:
            missing[module] = sorted(names)
    assert missing == {}


def test_setup_py_install_requires_is_requirements_txt():
    tree = ast.parse((REPO / "setup.py").read_text())
    kwargs = {kw.arg: kw.value for node in ast.walk(tree) if isinstance(node, ast.Call)
              and getattr(node.func, "id", None) == "setup" for kw in node.keywords}
    call = kwargs["install_requires"]
    assert isinstance(call, ast.Call) and call.func.id == "requirements" and not call.args   # read, not copied


def test_config_files_are_kept_once_in_git():
    assert not (REPO / PACKAGE / "config").exists()   # the wheel's copy is made at build time (setup.py)
    assert sorted(p.name for p in (REPO / "config").glob("*.yaml"))
