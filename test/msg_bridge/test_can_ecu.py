"""Tests for msg_bridge.ecu: acceptance, rejection, timeout safe stop, recovery, sender.

All timing is driven by the fed timestamps; nothing sleeps.
"""

import dataclasses
import itertools
import math

import can
import numpy as np
import pytest

from msg_bridge.bus import open_bus
from msg_bridge.codec import (
    ANGLE_RESOLUTION_RAD,
    AwoisvCodec,
    EcuFault,
    EcuState,
    decode_frame,
    frame_checksum,
)
from msg_bridge.ecu import SteeringCommandSender, SteeringEcu

N = 4
T = 0.02
ANGLES = np.array([0.30, 0.25, 0.10, 0.08, -0.10, -0.08, -0.30, -0.25])
TOL = 0.5 * ANGLE_RESOLUTION_RAD + 1e-12
_channel_ids = itertools.count()


def _cycle(enc, angles=ANGLES, speed=2.0, **drive):
    return enc.encode_cycle(angles, speed, drive.pop("accel", 1.0), **drive)


def _feed_all(ecu, frames, t):
    return [ecu.feed(f, t) for f in frames]


def _run(ecu, enc, t0, cycles, angles=ANGLES, **drive):
    """Feed `cycles` complete cycles, one per period T, from t0; return the next cycle time."""
    t = t0
    for _ in range(cycles):
        assert all(_feed_all(ecu, _cycle(enc, angles, **drive), t))
        t += T
    return t


def _flip_bit(msg, bit):
    data = bytearray(msg.data)
    data[bit // 8] ^= 1 << (bit % 8)
    return can.Message(arbitration_id=msg.arbitration_id, is_extended_id=False, dlc=8, data=data)


def _total_fed(c):
    return (
        c.accepted
        + c.bad_checksum
        + c.bad_mac
        + c.bad_counter
        + c.unknown_id
        + c.malformed
        + c.out_of_range
        + c.own_id_ignored
    )


# --- acceptance ------------------------------------------------------------------------


def test_waiting_until_first_complete_cycle():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    assert ecu.poll(0.0) is EcuState.WAITING
    assert ecu.wheel_angles is None and ecu.drive is None
    safe = ecu.command()
    assert safe.wheel_angles is None and safe.speed_mps == 0.0 and safe.safe_stop
    frames = _cycle(enc)
    _feed_all(ecu, frames[:-2], 0.0)  # axles 1..3 only
    assert ecu.state is EcuState.WAITING and ecu.wheel_angles is None
    _feed_all(ecu, frames[-2:], 0.001)
    assert ecu.state is EcuState.OK


def test_accepts_good_cycle():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    accepted = _feed_all(ecu, _cycle(enc, speed=-1.25, accel=0.5), 0.0)
    assert accepted == [True] * (N + 1)
    assert ecu.state is EcuState.OK
    np.testing.assert_allclose(ecu.wheel_angles, ANGLES, atol=TOL)
    assert ecu.drive.speed_mps == pytest.approx(
        -1.25
    ) and ecu.drive.accel_limit_mps2 == pytest.approx(0.5)
    cmd = ecu.command()
    assert (cmd.speed_mps, cmd.accel_limit_mps2, cmd.safe_stop) == (
        ecu.drive.speed_mps,
        0.5,
        False,
    )
    np.testing.assert_array_equal(cmd.wheel_angles, ecu.wheel_angles)
    c = ecu.counters
    assert c.accepted == N + 1 and _total_fed(c) == N + 1 and c.timeouts == 0


def test_exposed_angles_are_read_only_and_counters_a_snapshot():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    _feed_all(ecu, _cycle(enc), 0.0)
    with pytest.raises(ValueError):
        ecu.wheel_angles[0] = 1.0
    snapshot = ecu.counters
    snapshot.accepted = 99
    assert ecu.counters.accepted == N + 1


def test_drive_disable_and_safe_stop_request():
    ecu, enc = SteeringEcu(N, safe_decel_mps2=3.0), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 1, drive_enable=False)
    assert (
        ecu.state is EcuState.OK and ecu.command().speed_mps == 0.0 and not ecu.command().safe_stop
    )
    t = _run(ecu, enc, t, 1, safe_stop=True)
    assert ecu.state is EcuState.SAFE_STOP
    cmd = ecu.command()
    assert (cmd.speed_mps, cmd.accel_limit_mps2, cmd.safe_stop) == (0.0, 3.0, True)
    np.testing.assert_allclose(cmd.wheel_angles, ANGLES, atol=TOL)
    _run(ecu, enc, t, 1)
    assert ecu.state is EcuState.OK and ecu.command().speed_mps == pytest.approx(2.0)


def test_set_needs_all_axles_of_one_cycle():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    cycle_k = _cycle(enc, ANGLES)
    cycle_k1 = _cycle(enc, -ANGLES)
    # ECU starts listening mid-cycle: axles 3-4 of cycle k, then axles 1-2 of cycle k+1.
    assert all(_feed_all(ecu, cycle_k[2:N] + cycle_k1[:2], 0.0))
    assert ecu.wheel_angles is None  # frames of two cycles never form a set
    assert all(_feed_all(ecu, cycle_k1[2:], 0.001))
    np.testing.assert_allclose(ecu.wheel_angles, -ANGLES, atol=TOL)
    assert ecu.state is EcuState.OK and ecu.counters.bad_counter == 0


def test_stale_partial_set_is_discarded():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    frames = _cycle(enc)
    assert all(_feed_all(ecu, frames[: N - 1], 0.0))
    assert ecu.feed(frames[N - 1], 1.0)  # last axle arrives much later than the others
    assert ecu.wheel_angles is None


def test_first_frame_accepts_any_counter():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    for _ in range(7):
        _cycle(enc)  # sender has been running before the ECU started
    assert all(_feed_all(ecu, _cycle(enc), 0.0))
    assert ecu.state is EcuState.OK and ecu.counters.bad_counter == 0


def test_counter_wrap_is_in_sequence():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    _run(ecu, enc, 0.0, 40)  # counters wrap 15 -> 0 twice
    assert ecu.counters.accepted == 40 * (N + 1) and ecu.counters.bad_counter == 0


# --- rejection -------------------------------------------------------------------------


def test_rejects_bad_checksum_and_keeps_last_command():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 1)
    frames = _cycle(enc, -ANGLES, speed=5.0)
    corrupted = [_flip_bit(frames[0], 3), _flip_bit(frames[-1], 60)]
    assert [ecu.feed(f, t) for f in corrupted] == [False, False]
    _feed_all(ecu, frames[1:N], t)
    np.testing.assert_allclose(ecu.wheel_angles, ANGLES, atol=TOL)  # axle 1 missing: no new set
    assert ecu.drive.speed_mps == pytest.approx(2.0)
    c = ecu.counters
    assert c.bad_checksum == 2 and c.accepted == (N + 1) + (N - 1)


def test_rejects_repeated_counter_then_accepts_next():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    frames = _cycle(enc)
    _feed_all(ecu, frames, 0.0)
    assert ecu.feed(frames[-1], 0.001) is False  # exact repeat (replay / stuck sender)
    assert ecu.feed(frames[0], 0.001) is False
    assert ecu.counters.bad_counter == 2
    assert all(_feed_all(ecu, _cycle(enc), T))  # next counter value is in sequence again
    assert ecu.counters.bad_counter == 2


def test_rejects_counter_jump_and_resynchronises():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 1)
    _cycle(enc)  # one cycle lost on the bus
    jumped = _cycle(enc, -ANGLES, speed=4.0)
    assert _feed_all(ecu, jumped, t + T) == [False] * (N + 1)
    assert ecu.counters.bad_counter == N + 1
    np.testing.assert_allclose(ecu.wheel_angles, ANGLES, atol=TOL)
    assert ecu.drive.speed_mps == pytest.approx(2.0)
    assert all(_feed_all(ecu, _cycle(enc, -ANGLES, speed=4.0), t + 2 * T))
    np.testing.assert_allclose(ecu.wheel_angles, -ANGLES, atol=TOL)
    assert ecu.state is EcuState.OK


def test_rejects_out_of_range_command_with_valid_crc():
    ecu = SteeringEcu(N)
    wide = AwoisvCodec(N, max_steer_rad=math.radians(100))
    angles = ANGLES.copy()
    angles[3] = math.radians(95)
    results = _feed_all(ecu, _cycle(wide, angles), 0.0)
    assert results[1] is False and ecu.counters.out_of_range == 1
    assert ecu.wheel_angles is None and ecu.state is EcuState.WAITING


def test_counts_unknown_malformed_and_own_frames():
    ecu = SteeringEcu(2)
    enc8 = AwoisvCodec(8)
    bad = [
        can.Message(arbitration_id=0x555, is_extended_id=False, data=bytes(8)),  # unknown ID
        can.Message(arbitration_id=0x100, is_extended_id=True, data=bytes(8)),  # extended ID
        enc8.encode_steering([0.0] * 16)[5],  # axle 6 on a 2-axle ECU
        can.Message(arbitration_id=0x120, is_extended_id=False, data=bytes(5)),  # DLC 5
        can.Message(arbitration_id=0x100, is_extended_id=False, is_remote_frame=True, dlc=8),
        can.Message(is_error_frame=True),
        "not a frame",
        None,
        *enc8.encode_feedback([0.0] * 16)[:2],  # our own feedback IDs (udp_multicast echo)
        enc8.encode_status(EcuState.OK),
    ]
    assert [ecu.feed(m, 0.0) for m in bad] == [False] * len(bad)
    c = ecu.counters
    assert (c.unknown_id, c.malformed, c.own_id_ignored, c.accepted) == (3, 5, 3, 0)
    assert ecu.state is EcuState.WAITING


def test_never_raises_on_random_frames():
    rng = np.random.default_rng(7)
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    fed = 0
    for i in range(3000):
        frame_id = int(
            rng.choice(
                [0x100, 0x101, 0x103, 0x107, 0x120, 0x200, 0x300, int(rng.integers(0, 0x800))]
            )
        )
        dlc = int(rng.choice([8, 8, 8, 0, 3, 7]))
        msg = can.Message(
            arbitration_id=frame_id,
            is_extended_id=bool(rng.random() < 0.05),
            data=rng.integers(0, 256, dlc, dtype=np.uint8).tobytes(),
        )
        if dlc == 8 and rng.random() < 0.5:  # make half of them pass the checksum
            msg.data[7] = frame_checksum(frame_id, msg.data)
        ecu.feed(msg, i * 0.001)
        fed += 1
        if i % 50 == 0:
            for f in _cycle(enc):
                ecu.feed(f, i * 0.001)
                fed += 1
    c = ecu.counters
    assert _total_fed(c) == fed
    assert c.accepted > 0 and c.bad_checksum > 0 and c.malformed > 0 and c.unknown_id > 0
    assert ecu.wheel_angles is None or np.all(np.isfinite(ecu.wheel_angles))
    assert np.all(np.abs(ecu.safe_command().wheel_angles) <= math.pi / 2 + 1e-9)


# --- timeout and recovery --------------------------------------------------------------


def test_timeout_within_three_periods_holds_angles():
    ecu, enc = SteeringEcu(N, period_s=T, timeout_periods=3, safe_decel_mps2=2.5), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 10)
    last = t - T  # time of the last complete cycle
    assert ecu.poll(last + 3 * T - 1e-6) is EcuState.OK
    assert ecu.poll(last + 3 * T + 1e-6) is EcuState.TIMEOUT_SAFE_STOP
    assert ecu.counters.timeouts == 1
    safe = ecu.safe_command()
    np.testing.assert_allclose(safe.wheel_angles, ANGLES, atol=TOL)
    assert (safe.speed_mps, safe.accel_limit_mps2, safe.safe_stop) == (0.0, 2.5, True)
    cmd = ecu.command()
    np.testing.assert_array_equal(cmd.wheel_angles, safe.wheel_angles)
    assert (cmd.speed_mps, cmd.safe_stop) == (0.0, True)
    assert ecu.poll(last + 100 * T) is EcuState.TIMEOUT_SAFE_STOP and ecu.counters.timeouts == 1


def test_one_lost_frame_is_tolerated_two_are_not():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    k = 0
    for lost in (False, False, True, False, False, False):
        frames = _cycle(enc)
        _feed_all(ecu, frames[1:] if lost else frames, k * T)  # t = k * T as a real clock gives
        assert ecu.state is EcuState.OK, k
        k += 1
    assert ecu.counters.bad_counter == 1  # the frame after the lost one was a jump
    for _ in range(2):  # axle 1 lost twice in a row
        _feed_all(ecu, _cycle(enc)[1:], k * T)
        k += 1
    _feed_all(ecu, _cycle(enc), k * T)  # axle 1 back, but dropped as a jump: no set yet
    assert ecu.poll((k + 0.5) * T) is EcuState.TIMEOUT_SAFE_STOP
    assert ecu.counters.timeouts == 1


def test_timeout_when_one_axle_goes_silent():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 2)
    for k in range(4):
        frames = _cycle(enc)
        _feed_all(ecu, frames[:2] + frames[3:], t + k * T)  # axle 3 missing
    assert ecu.state is EcuState.TIMEOUT_SAFE_STOP
    assert ecu.counters.timeouts == 1 and ecu.command().speed_mps == 0.0


def test_timeout_when_drive_frames_stop():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 2)
    for k in range(4):
        _feed_all(ecu, enc.encode_steering(ANGLES), t + k * T)
    assert ecu.state is EcuState.TIMEOUT_SAFE_STOP


def test_timeout_is_detected_by_feed_as_well_as_poll():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    _run(ecu, enc, 0.0, 1)
    ecu.feed(can.Message(arbitration_id=0x555, is_extended_id=False, data=bytes(8)), 1.0)
    assert ecu.state is EcuState.TIMEOUT_SAFE_STOP


def test_recovers_after_timeout_only_after_rearm_cycles():
    ecu, enc = SteeringEcu(N, rearm_cycles=5), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 3)
    assert ecu.poll(t + 5 * T) is EcuState.TIMEOUT_SAFE_STOP
    restarted = AwoisvCodec(N)  # sender restarted: counters back at 0 (a jump for the ECU)
    new_angles = ANGLES * 0.5
    t = t + 6 * T
    # the first cycle is a counter jump (references survive the timeout): all dropped
    assert _feed_all(ecu, _cycle(restarted, new_angles, speed=1.0), t) == [False] * (N + 1)
    for k in range(1, 6):
        assert ecu.state is EcuState.TIMEOUT_SAFE_STOP, k
        cmd = ecu.command()  # not re-armed: the held angles and a stop, not the new command
        np.testing.assert_allclose(cmd.wheel_angles, ANGLES, atol=TOL)
        assert (cmd.speed_mps, cmd.safe_stop) == (0.0, True)
        assert all(_feed_all(ecu, _cycle(restarted, new_angles, speed=1.0), t + k * T))
    assert ecu.state is EcuState.OK  # 5 consecutive complete cycles
    np.testing.assert_allclose(ecu.command().wheel_angles, new_angles, atol=TOL)
    assert ecu.command().speed_mps == pytest.approx(1.0)
    c = ecu.counters
    assert c.bad_counter == N + 1 and c.timeouts == 1


def test_counter_error_restarts_the_rearm_run():
    ecu, enc = SteeringEcu(N, rearm_cycles=3), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 2)
    t += 5 * T
    assert ecu.poll(t) is EcuState.TIMEOUT_SAFE_STOP
    t = _run(ecu, enc, t, 2)
    _cycle(enc)  # one cycle lost: the next one is a jump and restarts the run
    _feed_all(ecu, _cycle(enc), t + T)
    t = _run(ecu, enc, t + 2 * T, 2)
    assert ecu.state is EcuState.TIMEOUT_SAFE_STOP
    _run(ecu, enc, t, 1)
    assert ecu.state is EcuState.OK


def test_frozen_sender_is_not_accepted_after_timeouts_and_latches_a_fault():
    """Issue 11 item 4: a sender repeating one cycle was accepted again after every timeout."""
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 2, speed=5.0)
    frozen = _cycle(enc, speed=5.0)
    commanded = []
    for k in range(200):  # the same frames every period for 4 s
        _feed_all(ecu, frozen, t + k * T)
        commanded.append(ecu.command().speed_mps)
    assert commanded.count(5.0) <= 3  # the first copy plus the timeout window, never again
    assert ecu.state is EcuState.FAULT and ecu.fault is EcuFault.STUCK_COUNTER
    assert ecu.command().safe_stop and ecu.command().speed_mps == 0.0
    status = decode_frame(ecu.status_message())
    assert (status.state, status.fault) == (EcuState.FAULT, EcuFault.STUCK_COUNTER)
    # the fault latches: a good sender does not clear it, reset() does
    t = _run_unchecked(ecu, AwoisvCodec(N), t + 200 * T, 10)
    assert ecu.state is EcuState.FAULT
    ecu.reset()
    assert ecu.state is EcuState.WAITING and ecu.fault is EcuFault.NONE
    _run(ecu, AwoisvCodec(N), t, 1)
    assert ecu.state is EcuState.OK


def _run_unchecked(ecu, enc, t0, cycles):
    t = t0
    for _ in range(cycles):
        _feed_all(ecu, _cycle(enc), t)
        t += T
    return t


def test_second_sender_with_the_next_counter_latches_a_fault():
    """Issue 11 item 8: a second sender sending counter+1 right after ours won every period."""
    ecu, ours, theirs = SteeringEcu(N), AwoisvCodec(N), AwoisvCodec(N)
    t = _run(ecu, ours, 0.0, 3)
    for _ in range(3):
        _cycle(theirs)  # the attacker's counters run one ahead of ours
    for k in range(10):
        _feed_all(ecu, _cycle(ours), t + k * T)
        _feed_all(ecu, _cycle(theirs, -ANGLES, speed=9.0), t + k * T + 0.001)
        if ecu.state is EcuState.FAULT:
            break
    assert k <= 1 and ecu.fault is EcuFault.SECOND_SENDER
    assert ecu.counters.second_sender >= 1
    cmd = ecu.command()
    assert cmd.safe_stop and cmd.speed_mps == 0.0


def test_second_sender_with_its_own_counters_latches_a_fault():
    ecu, ours, theirs = SteeringEcu(N), AwoisvCodec(N), AwoisvCodec(N)
    t = _run(ecu, ours, 0.0, 3)
    for _ in range(9):
        _cycle(theirs)
    _feed_all(ecu, _cycle(theirs, -ANGLES, speed=9.0), t - T + 0.002)  # same period as ours
    assert ecu.state is EcuState.FAULT and ecu.fault is EcuFault.SECOND_SENDER


def test_takeover_after_a_timeout_needs_rearm_cycles():
    """Issue 11 item 8: after a timeout the first frame of another sender was accepted."""
    ecu, ours, theirs = SteeringEcu(N), AwoisvCodec(N), AwoisvCodec(N)
    t = _run(ecu, ours, 0.0, 3)
    for _ in range(11):
        _cycle(theirs)
    t += 5 * T
    assert ecu.poll(t) is EcuState.TIMEOUT_SAFE_STOP
    _feed_all(ecu, _cycle(theirs, -ANGLES, speed=9.0), t)
    assert ecu.state is EcuState.TIMEOUT_SAFE_STOP and ecu.command().speed_mps == 0.0


def test_one_repeat_is_dropped_but_no_fault():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 1)
    frames = _cycle(enc)
    _feed_all(ecu, frames, t)
    _feed_all(ecu, frames, t + 0.6 * T)  # duplicated delivery of one cycle
    _run(ecu, enc, t + T, 3)
    assert ecu.state is EcuState.OK and ecu.fault is EcuFault.NONE


def test_lost_frame_between_two_cycles_of_one_period_is_no_fault():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 2)
    _cycle(enc)  # lost; the sender's next cycle follows within the same period (a watchdog cycle)
    _feed_all(ecu, _cycle(enc), t)
    _run(ecu, enc, t + T, 2)
    assert ecu.state is EcuState.OK and ecu.counters.second_sender == 0


def test_disabled_drive_and_zero_speed_stop_whatever_the_accel_limit():
    """Issue 11 item 5: AccelLimit 0 made DriveEnable = 0 and SpeedRef = 0 ineffective."""
    ecu, enc = SteeringEcu(N, safe_decel_mps2=2.5), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 1, speed=5.0, accel=0.0, drive_enable=False)
    cmd = ecu.command()
    assert (cmd.speed_mps, cmd.accel_limit_mps2) == (0.0, 2.5)
    t = _run(ecu, enc, t, 1, speed=0.0, accel=0.5)
    assert ecu.command().accel_limit_mps2 == 2.5
    _run(ecu, enc, t, 1, speed=0.0, accel=4.0)
    assert ecu.command().accel_limit_mps2 == 4.0


def test_enabled_drive_with_zero_accel_limit_is_rejected():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 1, speed=3.0)
    for k in range(4):
        frames = _cycle(enc, speed=5.0, accel=0.0)
        assert _feed_all(ecu, frames, t + k * T) == [True] * N + [False]
    assert ecu.counters.out_of_range == 4
    assert ecu.state is EcuState.TIMEOUT_SAFE_STOP and ecu.command().speed_mps == 0.0


def test_status_message_reports_state_and_counts():
    ecu, enc = SteeringEcu(N), AwoisvCodec(N)
    t = _run(ecu, enc, 0.0, 1)
    ecu.feed(_flip_bit(_cycle(enc)[0], 9), t)
    ecu.feed(can.Message(arbitration_id=0x120, is_extended_id=False, data=bytes(2)), t)
    ecu.poll(t + 1.0)
    status = decode_frame(ecu.status_message())
    assert status.state is EcuState.TIMEOUT_SAFE_STOP
    assert (status.rejected_checksum, status.rejected_malformed, status.timeouts) == (1, 1, 1)
    assert decode_frame(ecu.status_message()).counter == 1  # heartbeat counter rolls


# --- argument checks -------------------------------------------------------------------


def test_time_must_be_monotonic_and_finite():
    ecu = SteeringEcu(N)
    ecu.poll(1.0)
    with pytest.raises(ValueError, match="earlier than the previous"):
        ecu.poll(0.5)
    with pytest.raises(ValueError, match="not finite"):
        ecu.feed(can.Message(), float("nan"))
    with pytest.raises(ValueError, match="t: expected a time"):
        ecu.poll(None)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"n_axles": 0}, "n_axles"),
        ({"period_s": 0.0}, "period_s"),
        ({"period_s": float("inf")}, "period_s"),
        ({"timeout_periods": 0}, "timeout_periods"),
        ({"timeout_periods": 2.5}, "timeout_periods"),
        ({"rearm_cycles": 0}, "rearm_cycles"),
        ({"safe_decel_mps2": -1.0}, "safe_decel_mps2"),
        ({"max_steer_rad": 3.0}, "max_steer_rad"),
    ],
)
def test_constructor_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SteeringEcu(**{"n_axles": N, **kwargs})


def test_timeout_scales_with_arguments():
    ecu = SteeringEcu(2, period_s=0.1, timeout_periods=5)
    assert ecu.timeout_s == pytest.approx(0.5)
    assert dataclasses.asdict(ecu.counters) == dict.fromkeys(dataclasses.asdict(ecu.counters), 0)


# --- sender ----------------------------------------------------------------------------


def test_sender_to_ecu_over_virtual_bus():
    channel = f"awoisv-test-ecu-{next(_channel_ids)}"
    with open_bus("virtual", channel) as tx_bus, open_bus("virtual", channel) as rx_bus:
        sender, ecu = SteeringCommandSender(tx_bus, N), SteeringEcu(N)
        for k in range(20):
            angles = ANGLES * math.cos(k / 5)
            sent = sender.send(angles, 0.1 * k, 1.0)
            assert [f.arbitration_id for f in sent] == [0x100, 0x101, 0x102, 0x103, 0x120]
            for _ in sent:
                assert ecu.feed(rx_bus.recv(timeout=1.0), k * T)
            np.testing.assert_allclose(ecu.wheel_angles, angles, atol=TOL)
        assert ecu.state is EcuState.OK and ecu.drive.speed_mps == pytest.approx(1.9)
        assert ecu.counters.accepted == 20 * (N + 1) and ecu.counters.bad_counter == 0


def test_sender_sends_nothing_on_bad_input():
    channel = f"awoisv-test-ecu-{next(_channel_ids)}"
    with open_bus("virtual", channel) as tx_bus, open_bus("virtual", channel) as rx_bus:
        sender = SteeringCommandSender(tx_bus, N)
        bad = ANGLES.copy()
        bad[7] = float("nan")
        with pytest.raises(ValueError, match=r"wheel_angles\[7\] \(axle 4 right\)"):
            sender.send(bad, 1.0, 1.0)
        with pytest.raises(ValueError, match="speed_mps"):
            sender.send(ANGLES, 99.0, 1.0)
        assert rx_bus.recv(timeout=0.05) is None
        assert sender.codec.next_counter(0x100) == 0
