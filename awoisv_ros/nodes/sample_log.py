"""Fixed-capacity log of integer sample pairs (ns) for the nodes' benchmark stats files.

Two int64 columns preallocated with np.empty: a sample costs 16 bytes of pages touched as the log
fills (a Python list of tuples costs about 160), nothing is allocated per sample, and the log stops
at `capacity` (counted in `dropped`) so a long real-time run cannot grow without bound.
"""
from __future__ import annotations

import numpy as np

DEFAULT_CAPACITY = 1_000_000   # samples: 5.5 h at 50 Hz, 16 MB at most


class SampleLog:
    def __init__(self, capacity: int = DEFAULT_CAPACITY):
        self._data = np.empty((int(capacity), 2), dtype=np.int64)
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
