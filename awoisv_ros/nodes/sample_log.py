"""Fixed-capacity log of integer sample pairs (ns) for the nodes' benchmark stats files.

Two int64 columns preallocated and written once at construction (pre-faulted, as real-time code
does with the memory its loop uses): the log's pages are resident from the start, so it neither
page-faults in the loop nor grows the resident set as it fills (16 bytes per sample of capacity;
a Python list of tuples costs about 160 bytes per sample). Nothing is allocated per sample, and the
log stops at `capacity` (counted in `dropped`) so a long real-time run cannot grow without bound.
"""
from __future__ import annotations

import numpy as np

DEFAULT_CAPACITY = 1_000_000   # samples: 5.5 h at 50 Hz, 16 MB at most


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
