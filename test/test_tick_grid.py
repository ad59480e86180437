"""The real-time plant's wall-clock grid on a fake clock: sleep to the tick, overruns, restarts."""
import pytest

from awoisv_ros.sim.tick_grid import TickGrid


class FakeClock:
    def __init__(self):
        self.t = 100.0
        self.slept = []

    def __call__(self) -> float:
        return self.t

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.t += s


def test_on_time_periods_sleep_to_the_next_tick():
    clock = FakeClock()
    grid = TickGrid(0.02, clock, clock.sleep)
    assert grid.start() == 100.0
    for k in range(3):
        assert grid.begin() == pytest.approx(100.0 + 0.02 * k)
        clock.t += 0.005                       # the period's work
        grid.end(grid.lateness())
    assert clock.slept == pytest.approx([0.015] * 3) and grid.overruns == 0


def test_an_overrun_keeps_the_grid_and_a_long_one_restarts_it():
    clock = FakeClock()
    grid = TickGrid(0.02, clock, clock.sleep)
    grid.start()
    grid.begin()
    clock.t += 0.03                            # 10 ms late for the next tick
    grid.end(grid.lateness())
    assert grid.overruns == 1 and grid.max_late == pytest.approx(0.01) and grid.skipped == 0
    assert grid.begin() == pytest.approx(100.02)   # the late period still starts on its tick
    clock.t += 0.1                             # now 100.13: 0.09 s past the next tick (100.04), 4 periods
    grid.end(grid.lateness())
    assert grid.overruns == 2 and grid.skipped == 4 and grid.next_tick == clock.t   # restarted at now
