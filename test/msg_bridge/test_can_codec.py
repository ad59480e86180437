"""Tests for msg_bridge.codec: DBC content, round trips, counter, checksum, input checks."""

import math
import subprocess
import sys
from pathlib import Path

import can
import numpy as np
import pytest
from crccheck.crc import Crc8SaeJ1850

from msg_bridge import codec
from msg_bridge.codec import (
    ANGLE_RESOLUTION_RAD,
    DB,
    AwoisvCodec,
    AxleSteerFeedback,
    ChecksumError,
    DriveCommand,
    EcuState,
    MalformedFrameError,
    UnknownFrameError,
    clamp_wheel_angles,
    decode_feedback,
    decode_frame,
    frame_checksum,
)

REPO = Path(__file__).resolve().parents[2]
HALF_LSB_RAD = 0.5 * ANGLE_RESOLUTION_RAD


def _reseal(msg: can.Message, data: bytearray) -> can.Message:
    """Return the frame with new payload bytes 0..6 and a correct checksum."""
    data[7] = frame_checksum(msg.arbitration_id, data)
    return can.Message(arbitration_id=msg.arbitration_id, is_extended_id=False, dlc=8, data=data)


# --- DBC -------------------------------------------------------------------------------


def test_dbc_frames_ids_and_layout():
    expected = {f"SteerCmd_Axle{i}": 0x100 + i - 1 for i in range(1, 9)}
    expected |= {f"SteerFb_Axle{i}": 0x200 + i - 1 for i in range(1, 9)}
    expected |= {"DriveCmd": 0x120, "EcuStatus": 0x300}
    assert {m.name: m.frame_id for m in DB.messages} == expected
    for m in DB.messages:
        assert m.length == 8 and not m.is_extended_frame and not m.is_fd, m.name
        names = [s.name for s in m.signals]
        assert names[-2:] == ["Counter", "Checksum"], m.name
        assert (
            m.get_signal_by_name("Counter").length,
            m.get_signal_by_name("Checksum").start,
        ) == (4, 56)
    assert DB.buses[0].baudrate == 500_000


def test_dbc_signals_have_comments_units_and_ranges():
    physical_units = {
        "LeftAngle": "deg",
        "RightAngle": "deg",
        "SpeedRef": "m/s",
        "AccelLimit": "m/s^2",
    }
    for m in DB.messages:
        assert m.comment, m.name
        for s in m.signals:
            assert s.comment, f"{m.name}.{s.name}"
            assert s.minimum is not None and s.maximum is not None, f"{m.name}.{s.name}"
            if s.name in physical_units:
                assert s.unit == physical_units[s.name], f"{m.name}.{s.name}"
    angle = DB.get_message_by_name("SteerCmd_Axle1").get_signal_by_name("LeftAngle")
    assert (
        angle.is_signed
        and angle.scale <= 0.01
        and angle.minimum <= -90 - 5
        and angle.maximum >= 90 + 5
    )
    speed = DB.get_message_by_name("DriveCmd").get_signal_by_name("SpeedRef")
    assert speed.is_signed and speed.scale == 0.01 and speed.unit == "m/s"


def test_ecu_state_enum_matches_dbc_value_table():
    choices = DB.get_message_by_name("EcuStatus").get_signal_by_name("EcuState").choices
    assert {int(k): str(v) for k, v in choices.items()} == {int(s): s.name for s in EcuState}


def test_tx_id_sets_follow_dbc_senders():
    assert frozenset([*range(0x100, 0x108), 0x120]) == codec.TRACKER_TX_IDS
    assert frozenset([*range(0x200, 0x208), 0x300]) == codec.ECU_TX_IDS


def test_package_does_not_import_rclpy():
    code = "import sys, msg_bridge; assert 'rclpy' not in sys.modules, 'rclpy imported'"
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    for src in (REPO / "msg_bridge").glob("*.py"):
        assert "rclpy" not in src.read_text(), src.name


# --- round trips -----------------------------------------------------------------------


def test_steering_round_trip_every_lsb_over_full_range():
    enc = AwoisvCodec(n_axles=8)
    grid_deg = np.arange(-9000, 9001) * 0.01  # every 0.01 deg step from -90 to +90 deg
    grid = np.radians(grid_deg)
    padded = np.concatenate([grid, np.zeros(-len(grid) % 16)])
    decoded = []
    for chunk in padded.reshape(-1, 16):
        frames = enc.encode_steering(chunk)
        assert len(frames) == 8
        for f in frames:
            cmd = decode_frame(f)
            decoded += [cmd.left_rad, cmd.right_rad]
    np.testing.assert_allclose(decoded[: len(grid)], grid, rtol=0, atol=1e-12)


def test_steering_off_grid_values_within_half_lsb():
    rng = np.random.default_rng(1)
    enc = AwoisvCodec(n_axles=4)
    for _ in range(200):
        angles = rng.uniform(-math.pi / 2, math.pi / 2, 8)
        got = [
            a
            for f in enc.encode_steering(angles)
            for a in (decode_frame(f).left_rad, decode_frame(f).right_rad)
        ]
        assert np.max(np.abs(np.array(got) - angles)) <= HALF_LSB_RAD + 1e-12


def test_steering_frames_are_ordered_and_classic():
    frames = AwoisvCodec(3).encode_steering([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert [f.arbitration_id for f in frames] == [0x100, 0x101, 0x102]
    assert all(not f.is_extended_id and f.dlc == 8 and not f.is_fd for f in frames)
    cmds = [decode_frame(f) for f in frames]
    assert [c.axle for c in cmds] == [1, 2, 3]
    assert cmds[1].left_rad == pytest.approx(0.3, abs=HALF_LSB_RAD)
    assert cmds[1].right_rad == pytest.approx(0.4, abs=HALF_LSB_RAD)


def test_drive_round_trip_every_lsb_over_full_range():
    enc = AwoisvCodec()
    for raw in range(-2000, 2001):
        cmd = decode_frame(
            enc.encode_drive(raw * 0.01, 2.5, drive_enable=raw % 2 == 0, safe_stop=raw % 3 == 0)
        )
        assert isinstance(cmd, DriveCommand)
        assert cmd.speed_mps == pytest.approx(raw * 0.01, abs=1e-9)
        assert cmd.accel_limit_mps2 == pytest.approx(2.5)
        assert (cmd.drive_enable, cmd.safe_stop) == (raw % 2 == 0, raw % 3 == 0)


def test_feedback_round_trip_with_status_bits():
    enc = AwoisvCodec(2)
    angles = [math.radians(95.0), -0.5, 0.0, math.radians(-100.0)]
    frames = enc.encode_feedback(
        angles, faults=[False, True, True, False], at_target=[True, False]
    )
    fb = [decode_feedback(f) for f in frames]
    assert [f.arbitration_id for f in frames] == [0x200, 0x201]
    assert fb[0] == AxleSteerFeedback(1, fb[0].left_rad, fb[0].right_rad, False, True, True, 0)
    assert (fb[1].left_fault, fb[1].right_fault, fb[1].at_target) == (True, False, False)
    got = [fb[0].left_rad, fb[0].right_rad, fb[1].left_rad, fb[1].right_rad]
    np.testing.assert_allclose(got, angles, atol=HALF_LSB_RAD)


def test_decode_feedback_rejects_command_frame():
    with pytest.raises(UnknownFrameError, match="not a SteerFb"):
        decode_feedback(AwoisvCodec(1).encode_steering([0.0, 0.0])[0])


def test_status_round_trip_and_saturation():
    msg = AwoisvCodec().encode_status(
        EcuState.TIMEOUT_SAFE_STOP, rejected_checksum=3, rejected_counter=1000, timeouts=2
    )
    status = decode_frame(msg)
    assert msg.arbitration_id == 0x300
    assert status.state is EcuState.TIMEOUT_SAFE_STOP
    assert (status.rejected_checksum, status.rejected_counter, status.timeouts) == (3, 255, 2)
    assert (status.rejected_malformed, status.rejected_unknown) == (0, 0)


def test_status_rejects_bad_counts_and_state():
    enc = AwoisvCodec()
    with pytest.raises(ValueError, match="rejected_unknown"):
        enc.encode_status(EcuState.OK, rejected_unknown=-1)
    with pytest.raises(ValueError, match="timeouts"):
        enc.encode_status(EcuState.OK, timeouts=1.5)
    with pytest.raises(ValueError, match="state: 9 is not an EcuState"):
        enc.encode_status(9)


# --- counter ---------------------------------------------------------------------------


def test_counter_rolls_over_per_frame_id():
    enc = AwoisvCodec(2)
    steer_counters, drive_counters = [], []
    for _ in range(40):
        frames = enc.encode_steering([0.0] * 4)
        steer_counters.append([decode_frame(f).counter for f in frames])
    for _ in range(5):
        drive_counters.append(decode_frame(enc.encode_drive(0.0, 1.0)).counter)
    assert [c[0] for c in steer_counters] == [i % 16 for i in range(40)]
    assert all(c[0] == c[1] for c in steer_counters)  # axle frames run in step
    assert drive_counters == [0, 1, 2, 3, 4]  # independent of the steering IDs
    assert enc.next_counter(0x100) == 40 % 16


def test_cycle_is_axles_then_drive():
    frames = AwoisvCodec(4).encode_cycle([0.0] * 8, 1.0, 0.5)
    assert [f.arbitration_id for f in frames] == [0x100, 0x101, 0x102, 0x103, 0x120]


# --- checksum --------------------------------------------------------------------------


def test_crc_is_sae_j1850():
    assert Crc8SaeJ1850.calc(b"123456789") == 0x4B  # published check value
    assert frame_checksum(0x123, bytes(range(7))) == Crc8SaeJ1850.calc(
        b"\x01\x23" + bytes(range(7))
    )


def test_table_crc_equals_crccheck_on_random_frames():
    rng = np.random.default_rng(3)
    for _ in range(5000):
        frame_id = int(rng.integers(0, 0x800))
        payload = bytes(rng.integers(0, 256, 8, dtype=np.uint8))
        assert frame_checksum(frame_id, payload) == Crc8SaeJ1850.calc(frame_id.to_bytes(2, "big") + payload[:7])


@pytest.mark.parametrize(
    "make",
    [
        lambda e: e.encode_steering([0.7, -1.2, 0.0, 1.5])[1],
        lambda e: e.encode_drive(-3.21, 4.0, safe_stop=True),
        lambda e: e.encode_feedback([0.1, 0.2, 0.3, 0.4], at_target=[True, True])[0],
        lambda e: e.encode_status(EcuState.OK, rejected_checksum=7),
    ],
)
def test_every_single_bit_flip_is_detected(make):
    msg = make(AwoisvCodec(2))
    assert decode_frame(msg) is not None
    for bit in range(64):
        data = bytearray(msg.data)
        data[bit // 8] ^= 1 << (bit % 8)
        flipped = can.Message(
            arbitration_id=msg.arbitration_id, is_extended_id=False, dlc=8, data=data
        )
        with pytest.raises(ChecksumError):
            decode_frame(flipped)


def test_checksum_covers_frame_id():
    cmd = AwoisvCodec(1).encode_steering([0.2, 0.2])[
        0
    ]  # ID 0x100; 0x200 and 0x300 share the low byte
    for other in (0x200, 0x300, 0x101):
        moved = can.Message(arbitration_id=other, is_extended_id=False, dlc=8, data=cmd.data)
        with pytest.raises(ChecksumError):
            decode_frame(moved)


# --- decode errors ---------------------------------------------------------------------


def test_decode_rejects_unknown_extended_short_remote_and_fd():
    good = AwoisvCodec(1).encode_steering([0.0, 0.0])[0]
    with pytest.raises(UnknownFrameError, match="0x7FF"):
        decode_frame(can.Message(arbitration_id=0x7FF, is_extended_id=False, data=bytes(8)))
    with pytest.raises(UnknownFrameError, match="extended"):
        decode_frame(can.Message(arbitration_id=0x100, is_extended_id=True, data=good.data))
    with pytest.raises(MalformedFrameError, match="DLC 7"):
        decode_frame(can.Message(arbitration_id=0x100, is_extended_id=False, data=good.data[:7]))
    with pytest.raises(MalformedFrameError, match="remote"):
        decode_frame(
            can.Message(arbitration_id=0x100, is_extended_id=False, is_remote_frame=True, dlc=8)
        )
    with pytest.raises(MalformedFrameError, match="CAN FD"):
        decode_frame(
            can.Message(arbitration_id=0x100, is_extended_id=False, is_fd=True, data=good.data)
        )
    with pytest.raises(MalformedFrameError, match=r"can\.Message"):
        decode_frame(b"\x00" * 8)


def test_decode_rejects_value_outside_dbc_range_even_with_valid_checksum():
    msg = AwoisvCodec().encode_drive(0.0, 1.0)
    data = bytearray(msg.data)
    data[0:2] = (2500).to_bytes(2, "little", signed=True)  # 25.00 m/s > 20 m/s
    with pytest.raises(MalformedFrameError, match="SpeedRef"):
        decode_frame(_reseal(msg, data))
    status = AwoisvCodec().encode_status(EcuState.OK)
    data = bytearray(status.data)
    data[0] = 0x0F  # EcuState 15 is not defined
    with pytest.raises(MalformedFrameError, match="EcuState"):
        decode_frame(_reseal(status, data))


# --- encode input checks ---------------------------------------------------------------


@pytest.mark.parametrize(
    "bad, field",
    [
        (float("nan"), r"wheel_angles\[5\] \(axle 3 right\) = nan is not finite"),
        (float("inf"), r"wheel_angles\[5\] .* not finite"),
        (-float("inf"), r"wheel_angles\[5\] .* not finite"),
        (
            math.radians(90.02),
            r"wheel_angles\[5\] \(axle 3 right\) = 1.57115 rad \(90.02 deg\) "
            r"outside \+-1.5708 rad \(90 deg\)",
        ),
        (-2.0, r"wheel_angles\[5\] .* outside"),
    ],
)
def test_steering_rejects_non_finite_and_out_of_range(bad, field):
    enc = AwoisvCodec(4)
    angles = [0.0] * 8
    angles[5] = bad
    with pytest.raises(ValueError, match=field):
        enc.encode_steering(angles)
    assert enc.next_counter(0x100) == 0  # failed encode consumed no counter


def test_steering_accepts_exact_limit_and_float_round_off():
    enc = AwoisvCodec(1)
    edge = math.nextafter(math.pi / 2, 4.0)  # one ulp beyond pi/2, e.g. from atan2
    cmd = decode_frame(enc.encode_steering([edge, -math.pi / 2])[0])
    assert (cmd.left_rad, cmd.right_rad) == (math.pi / 2, -math.pi / 2)


def test_steering_rejects_wrong_shape_and_type():
    enc = AwoisvCodec(2)
    with pytest.raises(ValueError, match=r"wheel_angles: expected shape \(4,\), got \(3,\)"):
        enc.encode_steering([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="wheel_angles: expected a sequence of numbers"):
        enc.encode_steering(["a", 0, 0, 0])
    with pytest.raises(ValueError, match=r"expected shape \(4,\)"):
        enc.encode_steering(np.zeros((2, 2)))


def test_steering_degrees_are_numpys_for_arrays_lists_and_other_sequences():
    """The angles go to the DBC as numpy's clip(degrees(angles)) bit for bit, whichever container
    carries them (float64 array, list of floats, or the array path for ints and float32); one-ulp
    round-off beyond the limit is snapped to it."""
    rng = np.random.default_rng(4)
    limit = math.pi / 2
    for _ in range(200):
        angles = rng.uniform(-limit, limit, 8)
        angles[rng.integers(8)] = math.nextafter(limit, 4.0) * rng.choice([-1.0, 1.0])
        expected = np.clip(np.degrees(angles), -math.degrees(limit), math.degrees(limit)).tolist()
        for carrier in (angles, angles.tolist(), tuple(angles.tolist()), list(angles)):
            signals = AwoisvCodec(4)._steer_signals(carrier)
            got = [v for sig in signals for v in (sig["LeftAngle"], sig["RightAngle"])]
            assert got == expected
    ints = AwoisvCodec(1)._steer_signals([1, -1])
    assert [ints[0]["LeftAngle"], ints[0]["RightAngle"]] == np.degrees([1.0, -1.0]).tolist()
    bad = np.zeros(8)
    bad[3] = np.nan
    for carrier in (bad, bad.tolist(), bad.astype(np.float32)):
        with pytest.raises(ValueError, match=r"wheel_angles\[3\] \(axle 2 right\) = nan is not finite"):
            AwoisvCodec(4).encode_steering(carrier)


def test_custom_steering_limit():
    enc = AwoisvCodec(1, max_steer_rad=math.radians(30))
    with pytest.raises(ValueError, match="outside"):
        enc.encode_steering([math.radians(31), 0.0])
    with pytest.raises(ValueError, match="max_steer_rad"):
        AwoisvCodec(1, max_steer_rad=math.radians(101))
    with pytest.raises(ValueError, match="max_steer_rad"):
        AwoisvCodec(1, max_steer_rad=float("nan"))


@pytest.mark.parametrize("n", [0, 9, 2.5, True, "4"])
def test_n_axles_validated(n):
    with pytest.raises(ValueError, match="n_axles"):
        AwoisvCodec(n)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"speed_mps": float("nan")}, "speed_mps = nan is not finite"),
        ({"speed_mps": float("inf")}, "speed_mps = inf is not finite"),
        ({"speed_mps": 20.5}, r"speed_mps = 20.5 m/s outside \[-20, 20\]"),
        ({"speed_mps": "fast"}, "speed_mps: expected a number"),
        ({"accel_limit_mps2": -0.1}, "accel_limit_mps2 = -0.1 m/s\\^2 outside"),
        ({"accel_limit_mps2": float("nan")}, "accel_limit_mps2 = nan"),
    ],
)
def test_drive_rejects_bad_values(kwargs, field):
    enc = AwoisvCodec()
    args = {"speed_mps": 1.0, "accel_limit_mps2": 1.0, **kwargs}
    with pytest.raises(ValueError, match=field):
        enc.encode_drive(**args)
    assert enc.next_counter(0x120) == 0


def test_cycle_checks_everything_before_counting():
    enc = AwoisvCodec(2)
    with pytest.raises(ValueError, match="speed_mps"):
        enc.encode_cycle([0.0] * 4, float("nan"), 1.0)
    assert enc.next_counter(0x100) == 0 and enc.next_counter(0x120) == 0


def test_feedback_rejects_bad_flags_and_angles():
    enc = AwoisvCodec(2)
    with pytest.raises(ValueError, match="faults: expected 4 flags"):
        enc.encode_feedback([0.0] * 4, faults=[True])
    with pytest.raises(ValueError, match="at_target: expected a sequence"):
        enc.encode_feedback([0.0] * 4, at_target=1)
    with pytest.raises(ValueError, match=r"wheel_angles\[0\] .* outside"):
        enc.encode_feedback([math.radians(101), 0.0, 0.0, 0.0])


# --- clamp helper ----------------------------------------------------------------------


def test_clamp_limits_and_reports():
    angles = [0.1, 2.0, -3.0, -0.2]
    clamped, did = clamp_wheel_angles(angles)
    assert did is True
    np.testing.assert_array_equal(clamped, [0.1, math.pi / 2, -math.pi / 2, -0.2])
    assert angles == [0.1, 2.0, -3.0, -0.2]  # input untouched
    assert len(AwoisvCodec(2).encode_steering(clamped)) == 2  # clamped values always encode


def test_clamp_no_change_and_custom_limit():
    clamped, did = clamp_wheel_angles(np.array([0.5, -0.5]))
    assert did is False
    np.testing.assert_array_equal(clamped, [0.5, -0.5])
    clamped, did = clamp_wheel_angles([0.5, -0.5], max_steer_rad=0.25)
    assert did is True
    np.testing.assert_array_equal(clamped, [0.25, -0.25])


def test_clamp_refuses_non_finite():
    with pytest.raises(ValueError, match=r"wheel_angles\[1\] .* not finite"):
        clamp_wheel_angles([0.0, float("nan")])
    with pytest.raises(ValueError, match=r"wheel_angles\[0\] .* not finite"):
        clamp_wheel_angles([float("inf"), 0.0])
