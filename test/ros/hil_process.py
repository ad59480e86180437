"""An awoisv-hil run in its own process for the HIL tests, read line by line (no sleeps)."""
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LINE_TIMEOUT = 600.0   # s, only a bound for a broken run (the machine may be loaded): the tests wait on lines
MODULE = [sys.executable, "-m", "awoisv_ros.hil.runner", "--can", "inprocess"]


class Runner:
    """`command` (default: the runner module, one process on the virtual bus) with the run's
    options; `wait_line(text)` blocks until a line of its output contains text."""

    def __init__(self, out: Path, domain: int, *extra: str, command: list[str] = MODULE):
        argv = [*command, "--no-report", "--out", str(out), "--domain-id", str(domain), *extra]
        self.popen = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=ROOT, text=True)
        self.lines, self._queue = [], queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.popen.stdout:
            self._queue.put(line)
        self._queue.put(None)

    def wait_line(self, text: str) -> str:
        deadline = time.monotonic() + LINE_TIMEOUT
        while time.monotonic() < deadline:
            try:
                line = self._queue.get(timeout=1.0)
            except queue.Empty:
                continue
            assert line is not None, f"runner ended before {text!r}: {''.join(self.lines)}"
            self.lines.append(line)
            if text in line:
                return line
        raise AssertionError(f"no line with {text!r}: {''.join(self.lines)}")

    def rest(self) -> tuple[int, str]:
        """Exit code and the whole output, once the process has ended."""
        code = self.popen.wait(timeout=LINE_TIMEOUT)
        while (line := self._queue.get(timeout=LINE_TIMEOUT)) is not None:
            self.lines.append(line)
        return code, "".join(self.lines)


def run_dir_of(runner: Runner) -> Path:
    line = next(text for text in runner.lines if "run dir" in text)
    return Path(line.rsplit("run dir ", 1)[1].strip())
