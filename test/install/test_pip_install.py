"""`pip install <clone>` (not editable) into a fresh venv, the clone deleted afterwards: the
dependencies come through install_requires, the config files from inside the wheel, and the tools
and node modules work from a working directory outside the repo."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

from install_env import NODES, REPO


def _run(venv, argv, cwd, timeout=300):
    return subprocess.run(argv, cwd=cwd, env=venv.env, capture_output=True, text=True, timeout=timeout)


def test_awoisv_sim_runs_case1_from_the_pip_install(pip_venv, outside):
    proc = _run(pip_venv, [str(pip_venv.bin / "awoisv-sim"), "--scenario", "case1", "--duration", "5",
                           "--out", "run"], outside)
    assert proc.returncode == 0, f"awoisv-sim failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    metrics = json.loads((outside / "run" / "metrics.json").read_text())
    assert metrics["lateral_error_max_m"] < 1.0   # a tracking run, not an empty file


def test_node_modules_import_and_read_the_config_inside_the_wheel(pip_venv, outside):
    code = ("import importlib, awoisv_ros, awoisv_ros.resources as r\n"
            f"for n in {list(NODES)!r} + ['runtime', 'compose']:\n"
            "    importlib.import_module('awoisv_ros.nodes.' + n)\n"
            "print(awoisv_ros.__file__)\n"
            "for rel in ('config/mpc.yaml', 'config/nodes.yaml', 'config/scenarios/case3.yaml',\n"
            "            'data/tube_table.json', 'dbc/awoisv.dbc'):\n"
            "    print(r.locate(rel))\n"
            "print(r.source_root())\n")
    proc = _run(pip_venv, [pip_venv.python, "-c", code], outside)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = proc.stdout.splitlines()
    site = Path(lines[0]).parent.parent
    assert site.is_relative_to(pip_venv.prefix) and not Path(lines[0]).is_relative_to(REPO)
    for line in lines[1:-1]:
        assert line.endswith("(package)") and Path(line.split(" (")[0]).is_relative_to(site), line
    assert lines[-1] == "None"


def test_pip_installed_tools_answer_help(pip_venv, outside):
    names = ("awoisv-sim", "mpc_solver", "awoisv-tube-synthesis")
    procs = {n: subprocess.Popen([str(pip_venv.bin / n), "--help"], cwd=outside, env=pip_venv.env, text=True,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE) for n in names}
    outputs = {}
    for name, proc in procs.items():
        outputs[name], err = proc.communicate(timeout=300)
        assert proc.returncode == 0 and outputs[name].strip(), f"{name}: {err[-2000:]}"
    assert list(outside.iterdir()) == []
    assert "vehicle_4axle.yaml (package)" in " ".join(outputs["awoisv-sim"].split()), outputs["awoisv-sim"]
    assert "vehicle_4axle.yaml (package)" in outputs["mpc_solver"], outputs["mpc_solver"]


def test_the_wheel_requires_what_requirements_txt_lists(pip_venv, outside):
    code = "import importlib.metadata as m; print('\\n'.join(m.requires('awoisv_ros')))"
    proc = _run(pip_venv, [pip_venv.python, "-c", code], outside)
    assert proc.returncode == 0, proc.stderr[-2000:]
    wanted = [line.split("#", 1)[0].strip() for line in (REPO / "requirements.txt").read_text().splitlines()]
    assert _parsed(proc.stdout.splitlines()) == _parsed(w for w in wanted if w)


def _parsed(lines) -> set:
    from packaging.requirements import Requirement
    return {(r.name.lower(), frozenset(r.extras), r.specifier) for r in map(Requirement, lines)}
