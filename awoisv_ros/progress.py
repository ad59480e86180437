"""Progress bar of a run in scenario time (tqdm on stderr) with the real-time factor as postfix.

Used by the offline closed loop (awoisv-sim, awoisv-cases), the HIL runner (awoisv-hil) and the ROS
latency benchmark. `enabled=None` leaves the choice to tqdm: shown only when stderr is a terminal,
so logs of CI jobs and tests stay free of bar updates. The real-time factor is scenario seconds per
wall-clock second since scenario time first advanced (start-up excluded).
"""
from __future__ import annotations

import time

from tqdm import tqdm

BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s scenario [{elapsed}<{remaining}{postfix}]"
POSTFIX_PERIOD = 0.5   # s (wall) between real-time-factor updates


class ScenarioProgress:
    """`update(t)` with the current scenario time in s; `finish(reason)` sets the bar to its end and
    states why the run ended (also when it ended before the expected time). The bar runs to
    `expected_s` (the scenario's nominal duration, say) and, when a run goes on past it, to `limit_s`."""

    def __init__(self, expected_s: float, desc: str, enabled: bool | None = True, file=None,
                 limit_s: float | None = None):
        self.total = max(float(expected_s), 1e-9)
        self.limit = max(self.total, float(limit_s)) if limit_s is not None else self.total
        self._bar = tqdm(total=self.total, desc=desc, disable=False if enabled else None if enabled is None else True,
                         file=file, bar_format=BAR_FORMAT, mininterval=0.2, dynamic_ncols=True, leave=True)
        self.t = 0.0
        self._t0 = self._wall0 = None
        self._next_postfix = 0.0
        self.finished_reason: str | None = None

    @property
    def real_time_factor(self) -> float | None:
        if self._wall0 is None:
            return None
        wall = time.monotonic() - self._wall0
        return (self.t - self._t0) / wall if wall > 0.0 else None

    def update(self, t_s: float) -> None:
        """The run has reached scenario time t_s (s); never moves the bar back."""
        t_s = float(t_s)
        if t_s <= self.t:
            return
        now = time.monotonic()
        if self._wall0 is None:
            self._t0, self._wall0 = self.t, now
        self.t = t_s
        if t_s > self.total and self.limit > self.total:
            self.total = self._bar.total = self.limit
        self._bar.update(min(t_s, self.total) - self._bar.n)
        if now >= self._next_postfix:
            self._next_postfix = now + POSTFIX_PERIOD
            rtf = self.real_time_factor
            if rtf is not None:
                self._bar.set_postfix_str(f"{rtf:.2f}x real time", refresh=False)

    def finish(self, reason: str, complete: bool = True) -> None:
        """State `reason` and the real-time factor and close the bar (idempotent); `complete`: the run
        ended normally, so the bar is filled to its end even when that came before the nominal time
        (a run stopped by a fault keeps the bar where it stopped)."""
        if self.finished_reason is not None:
            return
        self.finished_reason = reason
        rtf = self.real_time_factor
        if complete:
            self._bar.update(self.total - self._bar.n)
        self._bar.set_postfix_str(f"{reason} at t = {self.t:.1f} s"
                                  + (f", {rtf:.2f}x real time" if rtf is not None else ""), refresh=False)
        self._bar.close()
