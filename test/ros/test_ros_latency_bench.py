"""benchmarks.ros_latency: which states a cycle answered, and the cause of each missed period."""
import pytest

pytest.importorskip("rclpy")   # benchmarks.ros_latency drives the HIL runner

import benchmarks.ros_latency as rl  # noqa: E402
from benchmarks.ros_latency import answered_states, missed_by_cause  # noqa: E402


def _event(stamp_ns, publish_late_ms, missed=True):
    return {"tick": stamp_ns, "stamp_ns": stamp_ns, "missed": missed, "publish_late_ms": publish_late_ms,
            "cycle_after_publish_ms": None, "next_tick_late_ms": 0.0}


def test_missed_periods_are_attributed_to_tracker_plant_or_can_delivery():
    latency = {1: 3.0, 2: 25.0, 3: 4.0, 4: 2.5}     # stamp -> ms from the stamp to the last frame
    events = [_event(1, 18.0),          # cycle on time from its stamp, but the state went out 18 ms late
              _event(2, 0.1),           # the cycle itself took longer than the period
              _event(5, 0.2),           # no cycle at all for this state
              _event(6, 0.3),
              _event(3, 1.0),           # sent 5 ms into the period, still missed: CAN delivery
              _event(4, 30.0, missed=False),   # an overrun record without a miss: not counted
              _event(7, 101.0)]         # published after its period ended (a plant stall): the
    #                                     tracker refuses so old a state, and no cycle could make it
    assert missed_by_cause(events, latency, 20.0) == {"no_cycle": 2, "tracker_late": 1, "plant_published_late": 2,
                                                      "can_delivery": 1}


def test_no_events_no_misses():
    assert missed_by_cause([], {}, 20.0) == {"no_cycle": 0, "tracker_late": 0, "plant_published_late": 0,
                                             "can_delivery": 0}


def test_states_are_answered_by_cycles_with_their_stamp_and_watchdog_cycles_are_left_out():
    states = {10, 20, 30, 40}
    latency = {10: 2.5, 20: 21.0, 40: 3.0, 35: 1.0}    # 35: a watchdog cycle, stamped with its own time
    cycles, no_cycle, late = answered_states(states, latency, 20.0)
    assert (cycles, no_cycle, late) == ([10, 20, 40], [30], [20])


def test_stages_run_from_one_nodes_receive_to_the_next_and_skip_missing_samples():
    from benchmarks.ros_latency import hops
    ms = 1_000_000
    s1, s2 = 1_000 * ms, 1_020 * ms      # two odometry stamps, ns
    received = {"path_preprocessor": {s1: s1 + 1 * ms, s2: s2 + 2 * ms},
                "mpc_solver": {s1: s1 + 2 * ms, s2: s2 + 4 * ms},
                "wheel_angles": {s1: s1 + 5 * ms},                    # s2 not logged
                "can_bridge": {s1: s1 + 6 * ms, s2: s2 + 9 * ms}}
    latency = {s1: 7.0, s2: 12.0}        # ms from the stamp to the last frame
    stages = hops([s1, s2], received, latency)
    assert [stages[k]["samples"] for k in stages] == [2, 2, 1, 1, 2]
    assert stages["plant -> path_preprocessor"]["median_ms"] == pytest.approx(1.5)
    assert stages["mpc_solver -> wheel_angles"]["max_ms"] == pytest.approx(3.0)
    assert stages["wheel_angles -> can_bridge"]["max_ms"] == pytest.approx(1.0)
    assert stages["can_bridge -> last frame"]["median_ms"] == pytest.approx(2.0)


def test_targets_follow_the_layout_and_check_both_latency_sources():
    cause = {"no_cycle": 0, "tracker_late": 1, "plant_published_late": 3, "can_delivery": 0}
    separate = {"layout": "one process per node", "missed_periods_by_cause": cause,
                "latency": {"median_ms": 2.5, "p99_ms": 6.5},
                "latency_from_odometry_in": {"median_ms": 2.0, "p99_ms": 5.0}}
    checks = {c["figure"]: c for c in rl.target_checks(separate)}
    assert checks["latency median from the stamp (ms)"]["met"] and checks["latency p99 from odometry-in (ms)"]["met"]
    assert not checks["latency p99 from the stamp (ms)"]["met"]
    assert checks["periods missed by the tracker"]["value"] == 1 and not checks["periods missed by the tracker"]["met"]
    composed = {"layout": "tracker composed, two hosts", "missed_periods_by_cause": cause,
                "latency": {"median_ms": 1.6}, "latency_from_odometry_in": {}}
    checks = rl.target_checks(composed)
    assert [(c["figure"], c["met"]) for c in checks] == [("latency median from the stamp (ms)", False),
                                                         ("latency median from odometry-in (ms)", False)]
