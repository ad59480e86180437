"""A HIL run whose disk fills up (issue 11 item 9): the recorder reports ENOSPC as an ERROR and keeps
the flushed part, the runner does not crash, prints the summary it cannot write and exits 1.
The full disk is a 768 KiB tmpfs mounted in a private mount namespace (unshare -m), invisible to
the rest of the machine; the run directory is copied out before the namespace ends."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from awoisv_ros.bag.reader import read_run  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def test_full_disk_during_a_hil_run_gives_errors_and_the_summary(tmp_path):
    if os.geteuid() != 0 or not shutil.which("unshare"):
        pytest.skip("needs root and unshare(1) for a private mount namespace with a small tmpfs")
    mnt, copied = tmp_path / "mnt", tmp_path / "copied"
    mnt.mkdir()
    script = (f"mount -t tmpfs -o size=768k awoisv_test {mnt} || exit 99; "
              f"{sys.executable} -m awoisv_ros.hil.runner --can inprocess --duration 12 --out {mnt}/runs; "
              f"rc=$?; cp -r {mnt}/runs {copied}; exit $rc")
    res = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", script],
                         capture_output=True, text=True, cwd=ROOT, timeout=600)
    if res.returncode == 99:
        pytest.skip(f"cannot mount a tmpfs in a private mount namespace: {res.stderr.strip()}")
    assert res.returncode == 1, res.stdout[-3000:] + res.stderr[-3000:]
    assert "Traceback" not in res.stdout + res.stderr
    out = res.stdout
    assert "cannot write" in out and "hil_summary.json: No space left on device; the summary follows" in out
    lines = out.splitlines()
    start = lines.index("{")
    summary = json.loads("\n".join(lines[start:lines.index("}", start) + 1]))
    assert summary["bag_complete"] is False
    errors = "\n".join(summary["errors"])
    assert "recording failed" in errors and "disk full (ENOSPC)" in errors and "awoisv-bag-reindex" in errors
    bag = next(copied.glob("*/bag"))
    run = read_run(bag)      # the part flushed before the disk filled up is readable
    assert run.unfinished and run.counts.get("/odom", 0) > 0
