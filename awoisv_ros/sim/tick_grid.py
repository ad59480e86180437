"""The real-time plant's 50 Hz wall-clock grid (ROS-free; clock and sleep injectable for tests).

Each period begins on its tick (`begin` returns it, s on the clock) and `end` then waits for the
next tick. A period that ends after the next tick is an overrun (counted, its lateness kept as
`max_late`): the next state goes out at once, keeping the grid; one that ends more than a whole
period late restarts the grid from now and counts the periods that had no tick of their own
(`skipped`).
"""
from __future__ import annotations

import time
from typing import Callable


class TickGrid:
    """period (s); clock: monotonic seconds; sleep: waits the given seconds."""

    def __init__(self, period: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        self.period, self.clock, self.sleep = float(period), clock, sleep
        self.next_tick: float | None = None
        self.overruns = 0
        self.skipped = 0
        self.max_late = 0.0   # s

    def start(self) -> float:
        """Put the first tick at now; returns it."""
        self.next_tick = self.clock()
        return self.next_tick

    def begin(self) -> float:
        """The tick of the period that begins now (s); moves the grid on by one period."""
        tick = self.next_tick
        self.next_tick += self.period
        return tick

    def lateness(self) -> float:
        """How late now is for the next tick (s; <= 0: early)."""
        return self.clock() - self.next_tick

    def end(self, late: float) -> None:
        """Close the period, `late` (s) as `lateness()` measured it: sleep to the next tick, or
        count the overrun (restarting the grid after more than a whole period)."""
        if late > 0.0:
            self.overruns += 1
            self.max_late = max(self.max_late, late)
            if late > self.period:
                self.skipped += int(late // self.period)
                self.next_tick = self.clock()
        else:
            self.sleep(-late)
