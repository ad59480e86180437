"""The README's parameter tables are the nodes' declarations (tools/param_tables.py)."""
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")  # the tables come from the nodes' declarations

ROOT = Path(__file__).resolve().parents[1]


def test_readme_parameter_tables_match_the_declarations():
    result = subprocess.run([sys.executable, str(ROOT / "tools" / "param_tables.py"), "--check"],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
