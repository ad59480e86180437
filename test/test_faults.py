"""Fault-injection core (awoisv_ros/faults) and the python-can bus wrapper (msg_bridge/faulty_bus)."""
import can
import numpy as np
import pytest

from awoisv_ros.faults import FAULT_FIELDS, FaultInjector, FaultSpec, corrupt_frame_data
from msg_bridge import FrameError, SteeringCommandSender, decode_frame
from msg_bridge.faulty_bus import FaultyBus


def test_default_spec_is_off_and_covers_no_topic():
    spec = FaultSpec()
    assert not spec.enabled and not spec.applies_to("/odom")
    assert {f.name for f in FAULT_FIELDS} == set(FaultSpec.__dataclass_fields__)


@pytest.mark.parametrize("bad", [{"fault_drop_rate": 1.5}, {"can_fault_loss_rate": -0.1},
                                 {"fault_delay": -1.0}, {"fault_jitter": float("nan")},
                                 {"fault_stall_period": 1.0, "fault_stall_duration": 1.0},
                                 {"fault_topics": [""]}, {"fault_delay": "0.1"}])
def test_bad_values_are_refused_naming_the_parameter(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        FaultSpec.from_params(bad)


def test_topic_selection_star_spares_diagnostics():
    spec = FaultSpec.from_params({"fault_drop_rate": 0.5})
    assert spec.applies_to("/odom") and not spec.applies_to("/diagnostics")
    only = FaultSpec.from_params({"fault_drop_rate": 0.5, "fault_topics": ["/odom"]})
    assert only.applies_to("/odom") and not only.applies_to("/awoisv/wheel_state")


def test_same_seed_same_decisions_other_seed_other_decisions():
    def drops(seed):
        inj = FaultInjector(FaultSpec(fault_seed=seed, fault_drop_rate=0.3), "/odom")
        return [inj.decide(0.02 * k).drop for k in range(500)]
    assert drops(1) == drops(1) and drops(1) != drops(2)
    rate = np.mean(drops(3))
    assert 0.25 < rate < 0.35          # binomial(500, 0.3): sd 0.02


def test_streams_are_independent():
    spec = FaultSpec(fault_seed=4, fault_drop_rate=0.5)
    a, b = FaultInjector(spec, "/odom"), FaultInjector(spec, "/odom")
    other = FaultInjector(spec, "/awoisv/wheel_state")
    seq_a = [a.decide(k).drop for k in range(200)]
    for k in range(200):               # interleaved traffic on another stream changes nothing
        other.decide(k)
    assert seq_a == [b.decide(k).drop for k in range(200)]


def test_delay_and_jitter_bounds():
    inj = FaultInjector(FaultSpec(fault_delay=0.1, fault_jitter=0.05), "/odom")
    delays = np.array([inj.decide(0.0).delay for _ in range(1000)])
    assert delays.min() >= 0.1 and delays.max() <= 0.15 and delays.std() > 0.01


def test_stalls_drop_everything_in_their_window_and_nothing_outside():
    inj = FaultInjector(FaultSpec(fault_stall_period=1.0, fault_stall_duration=0.2, fault_start=0.5), "x")
    t = np.arange(0.0, 3.5, 0.01)
    dropped = np.array([inj.decide(ti).drop for ti in t])
    phase = (t - 0.5) % 1.0
    expected = (t >= 0.5) & (phase >= 0.8 - 1e-9)
    assert np.array_equal(dropped[np.abs(phase - 0.8) > 1e-6], expected[np.abs(phase - 0.8) > 1e-6])
    assert inj.counts["stalled"] == dropped.sum() > 0


def test_stamp_offset_for_the_first_n_messages_after_the_start():
    inj = FaultInjector(FaultSpec(fault_stamp_offset=3600.0, fault_stamp_offset_count=2, fault_start=1.0), "x")
    offsets = [inj.decide(t).stamp_offset for t in (0.0, 0.5, 1.0, 1.5, 2.0, 2.5)]
    assert offsets == [0.0, 0.0, 3600.0, 3600.0, 0.0, 0.0]


def test_corrupt_flips_exactly_one_bit():
    data = bytes(range(8))
    out = corrupt_frame_data(data, 13)
    assert sum(bin(a ^ b).count("1") for a, b in zip(data, out)) == 1 and out[1] == data[1] ^ 0x20
    inj = FaultInjector(FaultSpec(can_fault_corrupt_rate=1.0), "can")
    flipped = inj.corrupt(0.0, data)
    assert sum(bin(a ^ b).count("1") for a, b in zip(data, flipped)) == 1


def _frames(loss=0.0, corrupt=0.0, cycles=50):
    """Frames of `cycles` command cycles sent through a FaultyBus, as received on the virtual bus."""
    tx = can.Bus(interface="virtual", channel="faults_test", receive_own_messages=False)
    rx = can.Bus(interface="virtual", channel="faults_test")
    bus = FaultyBus(tx, FaultInjector(FaultSpec(fault_seed=7, can_fault_loss_rate=loss,
                                                can_fault_corrupt_rate=corrupt), "can"))
    try:
        sender = SteeringCommandSender(bus, 4)
        for _ in range(cycles):
            sender.send(np.zeros(8), 2.0, 1.0)
        got = []
        while (msg := rx.recv(timeout=0.0)) is not None:
            got.append(msg)
        return got, bus.injector.counts
    finally:
        tx.shutdown()
        rx.shutdown()


def test_bus_wrapper_passes_everything_when_rates_are_zero():
    got, counts = _frames()
    assert len(got) == counts["frames"] == 50 * 5 and all(decode_frame(m) for m in got)


def test_bus_wrapper_loses_frames_at_the_loss_rate():
    got, counts = _frames(loss=0.2)
    assert len(got) == counts["frames"] - counts["lost"] and 25 < counts["lost"] < 75


def test_corrupted_frames_are_caught_by_the_receivers_checksum():
    got, counts = _frames(corrupt=0.3)
    rejected = 0
    for msg in got:
        try:
            decode_frame(msg)
        except FrameError:
            rejected += 1
    assert counts["corrupted"] > 0 and rejected == counts["corrupted"]
