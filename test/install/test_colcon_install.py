"""A colcon workspace build (no --symlink-install) used as ROS users use it, after src/ and build/
are gone: the six nodes start from install/awoisv_ros/lib/awoisv_ros, reach their ready state
and exit 0 on SIGINT; awoisv-hil from the install runs 15 s of Case 3 and writes bag and report.

The ready state of a node process is its `ready: <node>` INFO log line (nodes/runtime.py), logged
once the node is constructed: parameters declared and checked, config files read, bus opened."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import threading
from pathlib import Path

import pytest
from install_env import NODES, PACKAGE, REPO

pytestmark = pytest.mark.skipif(os.environ.get("AWOISV_PRIVATE_NETNS") != "1",
                                reason="needs the private network namespace (tools/in_private_netns.sh)")
READY_TIMEOUT = 120.0   # s, generous: start-up imports compete with the rest of the suite for CPU
DOMAIN_BASE = 160       # ROS_DOMAIN_ID of the first node; one domain per node so they stay apart
# s (wall), a hang guard only: a fresh install compiles the plant (numba) on its first run, and on a
# loaded machine lock-step sim time ran at 0.075x real time (the runner's own default would be 135 s)
HIL_TIMEOUT = 900


def _ros_env(install, domain: int) -> dict:
    env = dict(install.env)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


class NodeProcess:
    """A node executable whose stderr is read on a thread; `ready` is set on its ready line."""

    def __init__(self, argv, env, cwd):
        self.proc = subprocess.Popen(argv, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True)
        self.lines: list[str] = []
        self.ready = threading.Event()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line)
            if "]: ready: " in line:
                self.ready.set()
        self.ready.set()   # output closed: the process ended (checked by the caller)

    def output(self) -> str:
        return "".join(self.lines)


def test_installed_package_is_the_one_imported_and_reads_the_share_directory(colcon_install, outside):
    code = ("import awoisv_ros, awoisv_ros.resources as r; "
            "print(awoisv_ros.__file__); print(r.locate('config/mpc.yaml')); print(r.source_root())")
    out = subprocess.run([colcon_install.python, "-c", code], cwd=outside, env=colcon_install.env,
                         capture_output=True, text=True, timeout=60, check=True).stdout.splitlines()
    assert Path(out[0]).is_relative_to(colcon_install.prefix), out
    assert out[1] == f"{colcon_install.prefix / 'share' / PACKAGE / 'config' / 'mpc.yaml'} (ament)", out
    assert out[2] == "None" and not Path(out[0]).is_relative_to(REPO)


def test_six_nodes_start_get_ready_and_exit_0_on_sigint(colcon_install, outside):
    procs = {}
    try:
        for i, name in enumerate(NODES):
            argv = [str(colcon_install.bin / name)]
            if name == "recorder":
                argv += ["--ros-args", "-p", f"bag_path:={outside / 'bag'}"]
            procs[name] = NodeProcess(argv, _ros_env(colcon_install, DOMAIN_BASE + i), outside)
        for name, p in procs.items():
            assert p.ready.wait(READY_TIMEOUT), f"{name}: no ready line within {READY_TIMEOUT} s:\n{p.output()}"
            assert p.proc.poll() is None, f"{name} ended at start-up (exit {p.proc.returncode}):\n{p.output()}"
        for p in procs.values():
            p.proc.send_signal(signal.SIGINT)
        for name, p in procs.items():
            assert p.proc.wait(timeout=60) == 0, f"{name}: exit {p.proc.returncode} on SIGINT:\n{p.output()}"
            p.thread.join(timeout=10)
            assert "Traceback" not in p.output(), f"{name}:\n{p.output()}"
    finally:
        for p in procs.values():
            if p.proc.poll() is None:
                p.proc.kill()
                p.proc.wait()
    assert (outside / "bag" / "metadata.yaml").is_file()   # the recorder closed its bag on SIGINT
    assert sorted(p.name for p in outside.iterdir()) == ["bag"]   # nothing else written into the cwd


def test_awoisv_hil_from_the_install_runs_case3_and_writes_bag_and_report(colcon_install, outside):
    proc = subprocess.run([str(colcon_install.bin / "awoisv-hil"), "--scenario", "case3", "--duration", "15",
                           "--out", str(outside / "hil"), "--domain-id", str(DOMAIN_BASE + 10),
                           "--timeout", str(HIL_TIMEOUT)],
                          cwd=outside, env=_ros_env(colcon_install, DOMAIN_BASE + 10), capture_output=True,
                          text=True, timeout=HIL_TIMEOUT + 120)
    assert proc.returncode == 0, f"awoisv-hil failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    (run,) = (outside / "hil").iterdir()
    assert (run / "bag" / "metadata.yaml").is_file()
    summary = json.loads((run / "hil_summary.json").read_text())
    assert summary["errors"] == [], summary["errors"]
    metrics = json.loads((run / "report" / "metrics.json").read_text())
    assert metrics["samples"] >= 0.9 * 15 / 0.02   # 15 s of 50 Hz control periods in the bag
    assert metrics["solver_failures"] == 0


def test_every_installed_executable_answers_help_without_side_effects(colcon_install, tmp_path):
    """--help of every executable in lib/awoisv_ros (run side by side, each in its own empty cwd)."""
    names = sorted(p.name for p in colcon_install.bin.iterdir())
    assert set(NODES) <= set(names) and "awoisv-hil" in names and "awoisv_compose" in names
    procs = {}
    for name in names:
        cwd = tmp_path / name
        cwd.mkdir()
        procs[name] = (cwd, subprocess.Popen([str(colcon_install.bin / name), "--help"], cwd=cwd,
                                             env=colcon_install.env, stdout=subprocess.PIPE,
                                             stderr=subprocess.PIPE, text=True))
    share = colcon_install.prefix / "share" / PACKAGE
    for name, (cwd, proc) in procs.items():
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, f"{name} --help: exit {proc.returncode}\n{err[-3000:]}"
        assert out.strip(), f"{name} --help printed nothing"
        assert list(cwd.iterdir()) == [], f"{name} --help created {list(cwd.iterdir())}"
        if name in NODES:   # the parameter table, with units and the files defaults resolve to
            assert re.search(r"^  diagnostics_period: float \[s\] = \d", out, re.M), out
        if name == "wheel_angles":
            assert f"vehicle_file: str [-] = '' -> {share / 'config' / 'vehicle_4axle.yaml'} (ament)" in out, out


def test_install_layout_has_scripts_index_and_share_files(colcon_install):
    prefix = colcon_install.prefix
    for name in NODES + ("awoisv_compose", "awoisv-hil", "awoisv-sim", "awoisv-tube-synthesis"):
        script = colcon_install.bin / name
        assert script.is_file() and os.access(script, os.X_OK), script
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file()
    share = prefix / "share" / PACKAGE
    for rel in ("package.xml", "config/mpc.yaml", "config/nodes.yaml", "config/scenarios/case3.yaml",
                "data/tube_table.json", "dbc/awoisv.dbc", "launch/awoisv_hil.launch.py"):
        assert (share / rel).is_file(), rel
    assert not (colcon_install.root / "src").exists() and not (colcon_install.root / "build").exists()
