"""Fixed-capacity log of integer sample pairs (ns) for the nodes' benchmark stats files.

Two int64 columns preallocated and written once at construction (pre-faulted, as real-time code
does with the memory its loop uses): the log's pages are resident from the start, so it neither
page-faults in the loop nor grows the resident set as it fills (16 bytes per sample of capacity;
a Python list of tuples costs about 160 bytes per sample). Nothing is allocated per sample, and the
log stops at `capacity` (counted in `dropped`) so a long real-time run cannot grow without bound.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

DEFAULT_CAPACITY = 360_000   # samples: 2 h at 50 Hz, 5.8 MB


class SampleLog:
    def __init__(self, capacity: int = DEFAULT_CAPACITY):
        self._data = np.empty((int(capacity), 2), dtype=np.int64)
        self._data.fill(0)   # pre-fault every page now, not one at a time in the control loop
        self.size = 0
        self.dropped = 0

    def add(self, a: int, b: int) -> None:
        if self.size == len(self._data):
            self.dropped += 1
            return
        self._data[self.size] = (a, b)
        self.size += 1

    def column(self, i: int) -> np.ndarray:
        """Column i (0 or 1) of the samples logged so far (a view)."""
        return self._data[:self.size, i]

    def __len__(self) -> int:
        return self.size

    def columns(self, first: str, second: str) -> dict:
        """The samples as JSON-ready lists under the two names, with `samples_dropped`."""
        return {first: self.column(0).tolist(), second: self.column(1).tolist(), "samples_dropped": self.dropped}


def receive_log(stats_file: str, sim_time: bool) -> SampleLog | None:
    """The log of a node's input receive times: only in real time with a stats file."""
    return SampleLog() if stats_file and not sim_time else None


def write_receive_log(stats_file: str, log: SampleLog | None) -> None:
    """Write `log` as {stamp_ns: [...], receive_ns: [...]} (input stamp, wall-clock receive time,
    ns) to `stats_file`; nothing when there is no log."""
    if log is not None:
        Path(stats_file).write_text(json.dumps(log.columns("stamp_ns", "receive_ns")))
