"""Input freshness watchdog and dropped-message counter (no rclpy; times in s on the node clock).

An input is stale when its last sample is older than `periods * period`. Nodes feed the sample's
header stamp (the time of the odometry it derives from), so the age is the age of the data: a
node whose own clock or executor lags (in sim time the /clock subscription may skip samples or
start late) cannot mistake its delay for missing data. Inputs that never arrived are stale from
the moment the watchdog is armed (by the first sample of any input, so start-up is not reported
as a fault).

Stamps are bounded against the node clock (`StampWindow`): a sample stamped more than
`max_future` s ahead of the clock or more than `max_age` s behind it is refused and never fed,
so one bad stamp cannot hold an input fresh (a negative age) or block the samples after it. A
last stamp that the clock has fallen behind by more than `max_future` (the clock jumped back)
counts as stale too.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field


@dataclass(frozen=True)
class StampWindow:
    """Accepted header stamps: now - max_age <= stamp <= now + max_future (s, node clock)."""

    max_future: float = 0.5
    max_age: float = 2.0

    def __post_init__(self) -> None:
        if not (self.max_future >= 0 and self.max_age > 0):   # also refuses NaN
            raise ValueError(f"stamp window: max_future >= 0 s and max_age > 0 s needed, got "
                             f"{self.max_future}, {self.max_age}")

    def refusal(self, stamp: float, now: float) -> str:
        """'' when `stamp` (s) is acceptable at node time `now` (s), else why not."""
        if not stamp == stamp or stamp > now + self.max_future:
            return f"stamp {stamp:.3f} s is {stamp - now:.3f} s ahead of the node clock (limit {self.max_future} s)"
        if stamp < now - self.max_age:
            return f"stamp {stamp:.3f} s is {now - stamp:.3f} s old (limit {self.max_age} s)"
        return ""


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
    window: StampWindow = field(default_factory=StampWindow)
    refused: int = 0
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

    def admit(self, name: str, stamp: float, now: float) -> str:
        """Feed a sample stamped `stamp` (s) received at node time `now` (s) if its stamp lies in
        the window; returns '' when fed, else the reason it was refused (counted in `refused`)."""
        reason = self.window.refusal(stamp, now)
        if reason:
            self.refused += 1
            return reason
        if self.last.get(name, stamp) > now + self.window.max_future:
            del self.last[name]   # the clock jumped back: forget the stamp it left behind
        self.feed(name, stamp)
        return ""

    def too_old(self, stamp: float, now: float) -> bool:
        """A sample stamped `stamp` (s) is already older than the window at node time `now` (s)."""
        return now - stamp > self.timeout + 1e-9

    def age(self, name: str, t: float) -> float:
        """Age in s of the last sample (since arming when none arrived); inf before arming."""
        ref = self.last.get(name, self.armed_at)
        return float("inf") if ref is None else t - ref

    def check(self, t: float) -> list[str]:
        """Stale inputs at time t (empty before arming); updates trip/recovery counts."""
        if self.armed_at is None:
            return []
        stale = [n for n in self.names
                 if not -self.window.max_future - 1e-9 <= self.age(n, t) <= self.timeout + 1e-9]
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


@dataclass
class RearmGate:
    """After a stale trip, an input is acted on again only once it has been fresh `needed` times in
    a row (the first `needed - 1` are answered with the safe stop). A trip that comes within
    `window` s (node clock) of the last recovery doubles `needed`, up to `max_periods`: a link that
    keeps tripping stays in the safe stop longer instead of stuttering in and out of it; a trip
    after a clean `window` needs `periods` again."""

    periods: int = 5
    max_periods: int = 50
    window: float = 1.0
    needed: int = 0
    fresh: int = 0
    active: bool = False
    recovered_at: float | None = None
    trips: int = 0
    escalations: int = 0

    def __post_init__(self) -> None:
        if not (1 <= self.periods <= self.max_periods and self.window >= 0):
            raise ValueError(f"rearm: 1 <= periods <= max_periods and window >= 0 s needed, got "
                             f"{self.periods}, {self.max_periods}, {self.window}")
        self.needed = self.needed or self.periods

    def trip(self, t: float) -> None:
        """The input is stale at node time `t` (s): a new trip, or the current one goes on (the
        fresh run restarts)."""
        if not self.active:
            self.trips += 1
            soon = self.recovered_at is not None and t - self.recovered_at < self.window
            self.needed = min(2 * self.needed, self.max_periods) if soon else self.periods
            self.escalations += soon
            self.active = True
        self.fresh = 0

    def admit(self, t: float) -> bool:
        """A fresh sample at node time `t` (s): True when it may be acted on."""
        if not self.active:
            return True
        self.fresh += 1
        if self.fresh < self.needed:
            return False
        self.active, self.recovered_at = False, t
        return True

    def note(self) -> str:
        """What a diagnostic adds while the re-arm run is escalated ('' otherwise)."""
        if self.needed == self.periods:
            return ""
        return f" (intermittent: tripped again within {self.window:g} s of a recovery, re-arm run {self.needed})"
