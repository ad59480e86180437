"""Input freshness watchdog and dropped-message counter (no rclpy; times in s on the node clock).

An input is stale when its last sample is older than `periods * period`. Nodes feed the sample's
header stamp (the time of the odometry it derives from), so the age is the age of the data: a
node whose own clock or executor lags (in sim time the /clock subscription may skip samples or
start late) cannot mistake its delay for missing data. Inputs that never arrived are stale from
the moment the watchdog is armed (by the first sample of any input, so start-up is not reported
as a fault).
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field


@dataclass
class FreshnessWatchdog:
    """Tracks named inputs; `check(t)` returns the stale ones and counts stale episodes (trips)."""

    names: tuple[str, ...]
    period: float
    periods: int = 3
    last: dict = field(default_factory=dict)
    trips: int = 0
    recoveries: int = 0
    armed_at: float | None = None
    _stale: bool = False

    def __post_init__(self) -> None:
        if not self.period > 0 or int(self.periods) != self.periods or self.periods < 1:
            raise ValueError(f"watchdog: period > 0 s and integer periods >= 1 needed, got "
                             f"{self.period}, {self.periods}")

    @property
    def timeout(self) -> float:
        return self.periods * self.period

    def arm(self, t: float) -> None:
        if self.armed_at is None:
            self.armed_at = t

    def feed(self, name: str, stamp: float) -> None:
        """Sample of `name` with header stamp `stamp` (s); an older stamp than the last is ignored."""
        if name not in self.names:
            raise ValueError(f"watchdog: unknown input {name!r}")
        self.last[name] = max(stamp, self.last.get(name, stamp))
        self.arm(stamp)

    def age(self, name: str, t: float) -> float:
        """Age in s of the last sample (since arming when none arrived); inf before arming."""
        ref = self.last.get(name, self.armed_at)
        return float("inf") if ref is None else t - ref

    def check(self, t: float) -> list[str]:
        """Stale inputs at time t (empty before arming); updates trip/recovery counts."""
        if self.armed_at is None:
            return []
        stale = [n for n in self.names if self.age(n, t) > self.timeout + 1e-9]
        if stale and not self._stale:
            self.trips += 1
        elif not stale and self._stale:
            self.recoveries += 1
        self._stale = bool(stale)
        return stale

    @property
    def is_stale(self) -> bool:
        return self._stale


class DropCounter:
    """Counts dropped messages per reason; `should_warn` throttles log output per reason."""

    def __init__(self, warn_every: int = 50):
        self.counts: Counter = Counter()
        self.warn_every = warn_every

    def drop(self, reason: str) -> bool:
        """Count one drop; True when this one should be logged (1st, then every warn_every-th)."""
        self.counts[reason] += 1
        n = self.counts[reason]
        return n == 1 or n % self.warn_every == 0

    @property
    def total(self) -> int:
        return sum(self.counts.values())
