"""Freshness watchdog and drop counter (ROS-free logic used by every node)."""
import pytest

from awoisv_ros.nodes.watchdog import DropCounter, FreshnessWatchdog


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
