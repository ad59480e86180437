"""The command-timeout rule of the receiving side (no ROS): msg_bridge.SteeringEcu on the CAN
bus and plant_simulator's topic link use this one rule.

Times are passed in (s, on the caller's clock: simulated time, time.monotonic(), or a test's),
so the rule has no clock of its own. A command is fresh while every one of its inputs last
arrived at most `timeout_s` ago. States: WAITING until the first fresh moment; OK (SAFE_STOP
when the command itself asks for a stop) while fresh; a fresh command that lapses enters
TIMEOUT_SAFE_STOP (counted in `timeouts`) and stays there until `rearm_cycles` consecutive
complete cycles have arrived since, so a sender that paused, froze or was replaced is not trusted
again on its first cycle. Latched faults are the caller's (they take precedence over this rule).
"""
from __future__ import annotations

from .codec import EcuState

TIME_TOLERANCE_S = 1e-9  # float round-off allowed on the timeout boundary


class CommandTimeout:
    """timeout_s: freshness window (s); rearm_cycles: complete cycles in a row to leave a timeout."""

    def __init__(self, timeout_s: float, rearm_cycles: int):
        self.timeout_s, self.rearm_cycles = float(timeout_s), int(rearm_cycles)
        self.timeouts = 0
        self.reset()

    def reset(self) -> None:
        self.state = EcuState.WAITING
        self.run = 0   # complete cycles in a row (each within timeout_s of the previous)

    def fresh(self, t: float, *arrivals: float | None) -> bool:
        """Every input arrived (time in s) and none longer than timeout_s before t."""
        return all(a is not None and t - a <= self.timeout_s + TIME_TOLERANCE_S for a in arrivals)

    def cycle(self, continuous: bool) -> None:
        """A complete cycle arrived: the run goes on if it followed the previous one within the
        window (`continuous`), else it starts again at 1."""
        self.run = self.run + 1 if continuous else 1

    def break_run(self) -> None:
        """A bad or incomplete cycle: the run starts again from 0."""
        self.run = 0

    def update(self, fresh: bool, safe_stop: bool) -> bool:
        """Advance the state with this moment's freshness and the command's own stop request;
        True when the command lapsed just now (entered TIMEOUT_SAFE_STOP)."""
        if fresh:
            if self.state is EcuState.TIMEOUT_SAFE_STOP and self.run < self.rearm_cycles:
                return False
            self.state = EcuState.SAFE_STOP if safe_stop else EcuState.OK
            return False
        if self.state in (EcuState.OK, EcuState.SAFE_STOP):
            self.state = EcuState.TIMEOUT_SAFE_STOP
            self.timeouts += 1
            self.run = 0
            return True
        return False
