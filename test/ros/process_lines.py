"""A test's child process, its output read line by line on a thread (tests wait on lines, not sleeps)."""
import queue
import subprocess
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


class LineProcess:
    """`argv` run from the repository root with stdout and stderr joined; `wait_line(text)` blocks
    until an output line contains text, `rest()` until the process ends. `timeout` (s) only bounds
    a broken process."""

    def __init__(self, argv: list[str], env: dict | None = None, timeout: float = 600.0):
        self.timeout = timeout
        self.popen = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=ROOT,
                                      env=env, text=True)
        self.lines: list[str] = []
        self._queue: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.popen.stdout:
            self._queue.put(line)
        self._queue.put(None)

    def wait_line(self, text: str) -> str:
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            try:
                line = self._queue.get(timeout=1.0)
            except queue.Empty:
                continue
            if line is None:
                raise AssertionError(f"process ended before {text!r}: {''.join(self.lines)}")
            self.lines.append(line)
            if text in line:
                return line
        raise AssertionError(f"no line with {text!r} within {self.timeout} s: {''.join(self.lines)}")

    def rest(self) -> tuple[int, str]:
        """Exit code and the whole output, once the process has ended."""
        code = self.popen.wait(timeout=self.timeout)
        while (line := self._queue.get(timeout=self.timeout)) is not None:
            self.lines.append(line)
        return code, "".join(self.lines)
