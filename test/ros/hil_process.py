"""An awoisv-hil run in its own process for the HIL tests (process_lines.LineProcess)."""
import sys
from pathlib import Path

from process_lines import LineProcess

LINE_TIMEOUT = 600.0   # s, only a bound for a broken run (the machine may be loaded): the tests wait on lines
MODULE = [sys.executable, "-m", "awoisv_ros.hil.runner", "--can", "inprocess"]


class Runner(LineProcess):
    """`command` (default: the runner module, one process on the virtual bus) with the run's options."""

    def __init__(self, out: Path, domain: int, *extra: str, command: list[str] = MODULE):
        super().__init__([*command, "--no-report", "--out", str(out), "--domain-id", str(domain), *extra],
                         timeout=LINE_TIMEOUT)


def run_dir_of(runner: Runner) -> Path:
    line = next(text for text in runner.lines if "run dir" in text)
    return Path(line.rsplit("run dir ", 1)[1].strip())
