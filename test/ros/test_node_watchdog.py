"""Freshness watchdog and drop counter (ROS-free logic used by every node)."""
import pytest

from awoisv_ros.nodes.watchdog import DropCounter, FreshnessWatchdog, RearmGate, StampWindow


def test_not_stale_before_armed_then_stale_after_three_periods():
    wd = FreshnessWatchdog(("odom", "ref"), period=0.02, periods=3)
    assert wd.check(100.0) == []                    # nothing received yet: start-up, not a fault
    wd.feed("odom", 1.00)
    wd.feed("ref", 1.00)
    assert wd.check(1.06) == []                     # exactly 3 periods old: still fresh
    assert wd.check(1.0601) == ["odom", "ref"]      # older than 3 periods: stale
    assert wd.trips == 1 and wd.is_stale


def test_recovery_counts_and_partial_staleness():
    wd = FreshnessWatchdog(("odom", "ref"), period=0.02, periods=3)
    wd.feed("odom", 0.0)
    wd.feed("ref", 0.0)
    assert wd.check(0.1) == ["odom", "ref"]
    wd.feed("odom", 0.1)
    assert wd.check(0.1) == ["ref"]                 # one input back is not a recovery
    assert wd.recoveries == 0
    wd.feed("ref", 0.11)
    assert wd.check(0.11) == []
    assert (wd.trips, wd.recoveries) == (1, 1)
    assert wd.check(0.2) == ["odom", "ref"]
    assert wd.trips == 2


def test_input_never_received_goes_stale_from_arming():
    wd = FreshnessWatchdog(("a", "b"), period=0.02, periods=3)
    wd.feed("a", 5.0)                               # arms at 5.0; b never arrives
    wd.feed("a", 5.05)
    assert wd.check(5.05) == []
    assert wd.check(5.07) == ["b"]
    assert wd.age("b", 5.07) == pytest.approx(0.07)


def test_rejects_bad_configuration_and_unknown_input():
    with pytest.raises(ValueError):
        FreshnessWatchdog(("a",), period=0.0)
    with pytest.raises(ValueError):
        FreshnessWatchdog(("a",), period=0.02, periods=0)
    with pytest.raises(ValueError, match="unknown input"):
        FreshnessWatchdog(("a",), period=0.02).feed("b", 0.0)


def test_drop_counter_throttles_warnings():
    drops = DropCounter(warn_every=10)
    flags = [drops.drop("nan") for _ in range(25)]
    assert [i + 1 for i, f in enumerate(flags) if f] == [1, 10, 20]
    drops.drop("layout")
    assert drops.total == 26 and drops.counts["layout"] == 1


def test_stamps_outside_the_window_are_refused_and_never_fed():
    """One sample stamped 1 h ahead used to be kept as the newest: the age went negative and the
    input never went stale (issue 11 item 1)."""
    wd = FreshnessWatchdog(("odom",), period=0.02, periods=3, window=StampWindow(max_future=0.5, max_age=2.0))
    assert wd.admit("odom", 10.0, 10.0) == ""
    assert "ahead of the node clock" in wd.admit("odom", 10.0 + 3600.0, 10.01)
    assert "old" in wd.admit("odom", 5.0, 10.01)
    assert "ahead" in wd.admit("odom", float("nan"), 10.01)
    assert wd.refused == 3 and wd.last["odom"] == 10.0
    assert wd.check(10.1) == ["odom"]                       # goes stale as if nothing came
    assert wd.admit("odom", 10.1, 10.1) == "" and wd.check(10.1) == []   # recovers with sane stamps


def test_a_clock_that_jumps_back_makes_the_input_stale_then_recovers():
    wd = FreshnessWatchdog(("odom",), period=0.02, periods=3, window=StampWindow(max_future=0.5, max_age=2.0))
    wd.admit("odom", 100.0, 100.0)
    assert wd.check(100.0) == []
    assert wd.check(40.0) == ["odom"]                       # clock 60 s behind the last stamp: stale
    assert wd.admit("odom", 40.0, 40.0) == ""               # the stale stamp is forgotten, not kept
    assert wd.last["odom"] == 40.0 and wd.check(40.01) == []


def test_stamp_window_rejects_bad_limits():
    with pytest.raises(ValueError):
        StampWindow(max_future=-1.0, max_age=1.0)
    with pytest.raises(ValueError):
        StampWindow(max_future=0.5, max_age=float("nan"))


def _admitted(gate: RearmGate, t0: float, n: int, dt: float = 0.02) -> list[bool]:
    return [gate.admit(t0 + k * dt) for k in range(n)]


def test_rearm_gate_needs_a_fresh_run_and_escalates_on_trips_soon_after_recovery():
    gate = RearmGate(periods=5, max_periods=20, window=1.0)
    assert gate.admit(0.0)                                  # never tripped: acted on
    gate.trip(1.0)
    gate.trip(1.02)                                         # the same trip goes on: no new one
    assert gate.trips == 1 and _admitted(gate, 1.04, 5) == [False] * 4 + [True]
    gate.trip(1.5)                                          # 0.42 s after the recovery: intermittent
    assert gate.needed == 10 and gate.escalations == 1
    assert _admitted(gate, 1.52, 10) == [False] * 9 + [True]
    gate.trip(2.0)
    gate.trip(2.5)                                          # still in the safe stop: no escalation
    assert gate.needed == 20 and _admitted(gate, 2.52, 3) == [False] * 3
    gate.trip(2.6)                                          # a stale check restarts the fresh run
    assert _admitted(gate, 2.62, 20) == [False] * 19 + [True]
    gate.trip(3.0)
    assert gate.needed == 20                                # capped at max_periods
    assert _admitted(gate, 3.02, 20)[-1]
    gate.trip(3.4 + 1.0)                                    # a clean window since the recovery: back to 5
    assert gate.needed == 5 and gate.trips == 5


def test_rearm_gate_rejects_bad_configuration():
    for args in ((0, 5, 1.0), (6, 5, 1.0), (5, 50, -1.0), (5, 50, float("nan"))):
        with pytest.raises(ValueError, match="rearm"):
            RearmGate(*args)
