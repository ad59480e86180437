"""Fixtures of the install tests (see install_env.py): `colcon_install`, `pip_venv`, `outside`."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from install_env import PACKAGE, Install, clean_env, colcon, copy_repo, readme_workspace_commands


@pytest.fixture(scope="session")
def colcon_install(tmp_path_factory) -> Install:
    if colcon() is None:
        pytest.skip("colcon not installed (pip install colcon-common-extensions, see requirements-test.txt)")
    ws = tmp_path_factory.mktemp("ws")
    copy_repo(ws / "src" / PACKAGE)
    env = clean_env()
    env["COLCON_HOME"] = str(ws / "colcon_home")
    env["WS"] = str(ws)
    script = ("set -e\n" + readme_workspace_commands()
              + f'\n{sys.executable} -c "import json, os; print(json.dumps(dict(os.environ)))" > "$WS/env.json"\n')
    proc = subprocess.run(["bash", "-c", script], cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"README workspace commands failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    sourced = json.loads((ws / "env.json").read_text())
    shutil.rmtree(ws / "src")
    shutil.rmtree(ws / "build")
    prefix = ws / "install" / PACKAGE
    return Install(ws, prefix, prefix / "lib" / PACKAGE, sourced, sys.executable)


@pytest.fixture(scope="session")
def pip_venv(tmp_path_factory) -> Install:
    root = tmp_path_factory.mktemp("pip")
    clone = copy_repo(root / "clone")
    venv = root / "venv"
    env = clean_env()
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, env=env, timeout=120)
    # inside the private network namespace no index is reachable: `make install` keeps the
    # dependencies' wheels in .venv/wheelhouse, used as the (only) index here
    wheelhouse = Path(sys.prefix) / "wheelhouse"
    offline = ["--no-index", "--find-links", str(wheelhouse)] if wheelhouse.is_dir() else []
    proc = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--no-compile", *offline,
                           str(clone)],
                          cwd=root, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, (f"pip install failed (no {wheelhouse}? run `make install`):\n"
                                  f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    shutil.rmtree(clone)  # the installed package must not need its source
    env["PATH"] = os.pathsep.join([str(venv / "bin"), env["PATH"]])
    return Install(root, venv, venv / "bin", env, str(venv / "bin" / "python"))


@pytest.fixture
def outside(tmp_path) -> Path:
    """An empty working directory outside the repo."""
    d = tmp_path / "cwd"
    d.mkdir()
    return d
