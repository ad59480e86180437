"""Helpers of the install tests: the package as users install it, outside the source tree.

`colcon_install`: the README's workspace commands (section "Building in a ROS 2 workspace") run on
a copy of the repo as WS/src/awoisv_ros, without --symlink-install; then WS/src and WS/build are
deleted and the environment of `. install/setup.sh` is captured.
`pip_venv`: `pip install <copy of the repo>` (not editable) into a fresh venv.
Both live in a temporary directory; every command runs from a working directory outside the repo.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PACKAGE = "awoisv_ros"
NOT_COPIED = {".git", ".venv", "build", "install", "log", "results", ".pytest_cache"}
NODES = ("path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge", "plant_simulator", "recorder")
README_BLOCK = re.compile(r"<!-- workspace-build -->\s*```bash\n(.*?)```", re.S)


def copy_repo(dest: Path) -> Path:
    """The work tree (with uncommitted changes) without venv, build outputs and caches."""
    shutil.copytree(REPO, dest, ignore=lambda d, names: [n for n in names if Path(d) == REPO and n in NOT_COPIED
                                                         or n in ("__pycache__",) or n.endswith(".egg-info")])
    return dest


def clean_env() -> dict:
    """This process's environment without any ROS workspace, colcon or Python path settings."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("COLCON", "AMENT_", "PYTHONPATH", "ROS_", "CMAKE_PREFIX_PATH", "VIRTUAL_ENV"))}
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def readme_workspace_commands() -> str:
    """The bash block of the README's workspace section that builds the package."""
    match = README_BLOCK.search((REPO / "README.md").read_text())
    assert match, "README.md: no <!-- workspace-build --> bash block"
    return match.group(1)


def colcon() -> str | None:
    beside_python = Path(sys.executable).parent / "colcon"
    return str(beside_python) if beside_python.is_file() else shutil.which("colcon")


@dataclass
class Install:
    root: Path          # the temporary directory holding it
    prefix: Path        # install/awoisv_ros (colcon) or the venv
    bin: Path           # where the executables are
    env: dict           # environment to run them with
    python: str         # interpreter that sees the installed package
