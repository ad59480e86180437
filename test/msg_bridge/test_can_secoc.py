"""Tests for msg_bridge.secoc: the SecOC DBC variant, key files, and authenticated frames at the ECU
(good frames accepted; forged, replayed and wrong-key frames rejected and the ECU goes safe)."""

import itertools
import json
import os

import can
import numpy as np
import pytest

from msg_bridge.bus import open_bus
from msg_bridge.codec import COMMAND_IDS, DB, ECU_TX_IDS, AwoisvCodec, EcuFault, EcuState
from msg_bridge.ecu import SteeringCommandSender, SteeringEcu
from msg_bridge.secoc import (
    SECOC_DB,
    AuthenticationError,
    SecOc,
    load_key,
    main,
    security_from_params,
    write_key_file,
)

N = 4
T = 0.02
KEY = bytes(range(16))
OTHER_KEY = bytes(range(1, 17))
ANGLES = np.array([0.30, 0.25, 0.10, 0.08, -0.10, -0.08, -0.30, -0.25])
_channels = itertools.count()


def _pair(key=KEY, rx_key=None):
    return AwoisvCodec(N, security=SecOc(key)), SteeringEcu(N, security=SecOc(rx_key or key))


def _run(ecu, enc, t, cycles, **kw):
    for _ in range(cycles):
        assert all(ecu.feed(f, t) for f in enc.encode_cycle(ANGLES, kw.get("speed", 2.0), 1.0))
        t += T
    return t


def _layout(signals):
    return [(s.name, s.start, s.length, s.byte_order, s.is_signed, s.scale, s.offset, s.minimum,
             s.maximum, s.unit) for s in signals]


def test_secoc_dbc_keeps_the_ecu_frames_and_the_command_signals():
    for fid in ECU_TX_IDS:
        assert _layout(SECOC_DB.get_message_by_frame_id(fid).signals) == _layout(
            DB.get_message_by_frame_id(fid).signals)
    for fid in COMMAND_IDS:
        base, sec = DB.get_message_by_frame_id(fid), SECOC_DB.get_message_by_frame_id(fid)
        data = [s for s in base.signals if s.name not in ("Counter", "Checksum")]
        assert _layout(s for s in sec.signals if s.name not in ("Freshness", "Mac")) == _layout(data)
        assert max(s.start + s.length for s in data) <= 32  # the authentic payload is bytes 0..3
        assert {s.name: (s.start, s.length) for s in sec.signals if s.name in ("Freshness", "Mac")} == {
            "Freshness": (32, 8), "Mac": (40, 24)}


def test_good_frames_are_accepted_and_lost_frames_bridged():
    enc, ecu = _pair()
    t = _run(ecu, enc, 0.0, 300)  # freshness wraps its 8 bits
    assert ecu.state is EcuState.OK and ecu.counters.accepted == 300 * (N + 1)
    np.testing.assert_allclose(ecu.wheel_angles, ANGLES, atol=1e-4)
    for _ in range(3):
        enc.encode_cycle(ANGLES, 2.0, 1.0)  # three cycles lost
    frames = enc.encode_cycle(ANGLES, 3.0, 1.0)
    assert [ecu.feed(f, t) for f in frames] == [False] * (N + 1)  # a jump, as with the counter
    assert ecu.counters.bad_mac == 0 and ecu.counters.bad_counter == N + 1
    _run(ecu, enc, t + T, 1, speed=3.0)
    assert ecu.state is EcuState.OK and ecu.drive.speed_mps == pytest.approx(3.0)


def test_forged_frame_is_rejected_and_the_ecu_goes_safe():
    enc, ecu = _pair()
    t = _run(ecu, enc, 0.0, 3)
    forged = AwoisvCodec(N).encode_drive(9.0, 5.0)  # CRC frame, no MAC
    data = bytearray(enc.encode_drive(2.0, 1.0).data)
    data[0] ^= 0x40  # a tampered speed
    tampered = can.Message(arbitration_id=0x120, is_extended_id=False, data=data)
    assert ecu.feed(forged, t) is False and ecu.feed(tampered, t) is False
    assert ecu.counters.bad_mac == 2
    assert ecu.state is EcuState.FAULT and ecu.fault is EcuFault.AUTHENTICATION
    cmd = ecu.command()
    assert cmd.safe_stop and cmd.speed_mps == 0.0
    _run_unchecked = [ecu.feed(f, t + T) for f in enc.encode_cycle(ANGLES, 2.0, 1.0)]
    assert any(_run_unchecked) and ecu.state is EcuState.FAULT  # good frames again: still latched


def test_replayed_frames_are_rejected():
    enc, ecu = _pair()
    recorded = enc.encode_cycle(ANGLES, 8.0, 1.0)
    assert all(ecu.feed(f, 0.0) for f in recorded)  # the attacker records a genuine cycle
    t = _run(ecu, enc, T, 20)
    assert ecu.state is EcuState.OK
    assert ecu.feed(recorded[-1], t) is False  # an old DriveCmd: its freshness is behind
    assert ecu.counters.bad_mac == 1 and ecu.fault is EcuFault.AUTHENTICATION
    assert ecu.command().speed_mps == 0.0


def test_replay_after_a_timeout_is_rejected():
    enc, ecu = _pair()
    old = [enc.encode_cycle(ANGLES, 8.0, 1.0) for _ in range(8)]
    t = 0.0
    for cycle in old:
        assert all(ecu.feed(f, t) for f in cycle)
        t += T
    assert ecu.poll(t + 10 * T) is EcuState.TIMEOUT_SAFE_STOP
    t += 11 * T
    for cycle in old:  # the whole recording again, in order, after the timeout
        for f in cycle:
            ecu.feed(f, t)
        t += T
    assert ecu.state is EcuState.FAULT and ecu.command().speed_mps == 0.0


def test_wrong_key_frames_are_rejected():
    enc, ecu = _pair(KEY, OTHER_KEY)
    assert [ecu.feed(f, 0.0) for f in enc.encode_cycle(ANGLES, 2.0, 1.0)] == [False] * (N + 1)
    assert ecu.counters.bad_mac == N + 1 and ecu.state is EcuState.FAULT
    status = ecu.status_message()
    assert status.data[0] >> 4 == EcuFault.AUTHENTICATION  # FaultCode in EcuStatus


def test_repeat_of_the_last_frame_is_a_counter_repeat_not_a_mac_failure():
    enc, ecu = _pair()
    t = _run(ecu, enc, 0.0, 2)
    frames = enc.encode_cycle(ANGLES, 2.0, 1.0)
    for f in frames:
        ecu.feed(f, t)
    assert ecu.feed(frames[-1], t + 0.6 * T) is False
    assert ecu.counters.bad_counter == 1 and ecu.counters.bad_mac == 0 and ecu.state is EcuState.OK


def test_verify_rejects_other_frames_cleanly():
    sec = SecOc(KEY)
    with pytest.raises(AuthenticationError):
        sec.verify(can.Message(arbitration_id=0x100, is_extended_id=False, data=bytes(8)))
    with pytest.raises(ValueError, match="not a SecOC command frame"):
        sec.verify(can.Message(arbitration_id=0x300, is_extended_id=False, data=bytes(8)))
    with pytest.raises(ValueError, match="DLC"):
        sec.verify(can.Message(arbitration_id=0x100, is_extended_id=False, data=bytes(4)))


def test_sender_to_ecu_over_virtual_bus():
    channel = f"awoisv-test-secoc-{os.getpid()}-{next(_channels)}"
    with open_bus("virtual", channel) as tx, open_bus("virtual", channel) as rx:
        sender = SteeringCommandSender(tx, N, security=SecOc(KEY))
        ecu = SteeringEcu(N, security=SecOc(KEY))
        for k in range(10):
            for _ in sender.send(ANGLES, 1.5, 1.0):
                assert ecu.feed(rx.recv(timeout=1.0), k * T)
        assert ecu.state is EcuState.OK and ecu.drive.speed_mps == pytest.approx(1.5)


def test_key_files(tmp_path):
    path = write_key_file(tmp_path / "k")
    assert len(load_key(path)) == 16 and (path.stat().st_mode & 0o777) == 0o600
    assert main(["keygen", str(tmp_path / "k2")]) == 0 and len(load_key(tmp_path / "k2")) == 16
    (tmp_path / "short").write_text("abcd\n")
    with pytest.raises(ValueError, match="short: expected 32 hex digits"):
        load_key(tmp_path / "short")
    with pytest.raises(ValueError, match="missing: cannot read"):
        load_key(tmp_path / "missing")
    (tmp_path / "bin").write_bytes(b"\xff\xfe" * 16)
    with pytest.raises(ValueError, match="bin"):
        load_key(tmp_path / "bin")
    assert security_from_params("none", "") is None
    assert isinstance(security_from_params("secoc", str(path)), SecOc)
    with pytest.raises(ValueError, match="can_key_file"):
        security_from_params("secoc", "")
    with pytest.raises(ValueError, match="can_security"):
        security_from_params("tls", "")


def test_latency_benchmark_runs_and_writes_its_figures(tmp_path, capsys):
    from benchmarks.can_secoc import main as bench

    assert bench(["--cycles", "20", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "secoc/none total median ratio" in out and "p99" in out
    result = json.loads((tmp_path / "can_secoc.json").read_text())
    assert set(result["secoc"]) == {"encode", "verify", "total"} and result["frames_per_cycle"] == 5
