"""Packaging: package.xml contents and a colcon build of a copy of the package into tmp_path."""
import ast
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = "awoisv_ros"
ROS_EXEC_DEPENDS = {"rclpy", "std_msgs", "geometry_msgs", "nav_msgs", "sensor_msgs", "diagnostic_msgs",
                    "rosgraph_msgs"}
NOT_COPIED = {".git", ".venv", "build", "install", "log", "results", ".pytest_cache"}


def _console_scripts() -> list[str]:
    """Names in setup.py's CONSOLE_SCRIPTS, read with ast (setup() is not executed)."""
    tree = ast.parse((REPO / "setup.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "CONSOLE_SCRIPTS" for t in node.targets):
            return [name for name, _target in ast.literal_eval(node.value)]
    raise AssertionError("setup.py defines no CONSOLE_SCRIPTS")


def _colcon() -> str | None:
    beside_python = Path(sys.executable).parent / "colcon"
    return str(beside_python) if beside_python.is_file() else shutil.which("colcon")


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


def test_colcon_build_installs_scripts_index_and_config(tmp_path):
    colcon = _colcon()
    if colcon is None:
        pytest.skip("colcon not installed (pip install colcon-common-extensions)")
    repo_outputs = {n for n in ("build", "install", "log") if (REPO / n).exists()}
    src = tmp_path / "src" / PACKAGE
    shutil.copytree(REPO, src, ignore=lambda d, names: [n for n in names if Path(d) == REPO and n in NOT_COPIED
                                                         or n == "__pycache__"])
    env = {k: v for k, v in os.environ.items() if not k.startswith(("COLCON", "AMENT_", "PYTHONPATH"))}
    env["COLCON_HOME"] = str(tmp_path / "colcon_home")
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    cmd = [colcon, "--log-base", str(tmp_path / "log"), "build", "--base-paths", str(tmp_path / "src"),
           "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install"),
           "--event-handlers", "console_direct-"]
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"colcon build failed:\n{proc.stdout}\n{proc.stderr}"
    prefix = tmp_path / "install" / PACKAGE  # colcon's default isolated layout
    for name in _console_scripts():
        script = prefix / "lib" / PACKAGE / name
        assert script.is_file() and os.access(script, os.X_OK), script
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file()
    assert (prefix / "share" / PACKAGE / "package.xml").is_file()
    assert (prefix / "share" / PACKAGE / "config" / "vehicle_4axle.yaml").is_file()
    assert list((prefix / "lib").glob(f"python3*/site-packages/{PACKAGE}/kinematics.py"))
    assert {n for n in ("build", "install", "log") if (REPO / n).exists()} == repo_outputs  # repo untouched
