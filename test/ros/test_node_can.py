"""CAN side of the ROS layer (rclpy, one process, python-can virtual bus): can_bridge encodes the
commands, plant_simulator's ECU rejects bad frames, times out to the safe state and runs lock-step."""
import json
import math
import os
import time

import can
import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.hil import runner  # noqa: E402
from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import qos  # noqa: E402
from awoisv_ros.nodes.can_bridge import CanBridgeNode  # noqa: E402
from awoisv_ros.nodes.diagnostics import ERROR, WARN, level_of, status_values  # noqa: E402
from awoisv_ros.nodes.plant_simulator import PlantSimulatorNode  # noqa: E402
from awoisv_ros.nodes.recorder import RecorderNode  # noqa: E402
from msg_bridge import AwoisvCodec, EcuFault, EcuState, SteeringCommandSender, SteeringEcu, decode_frame, open_bus  # noqa: E402
from msg_bridge.secoc import SecOc, load_key, write_key_file  # noqa: E402

DOMAIN_ID = 74
NS = 1_000_000_000
NAMES = cv.wheel_joint_names(4)
ANGLES = np.radians([5.0, 4.0, 2.0, 1.5, -2.0, -1.5, -5.0, -4.0])


def _drain(bus, timeout=0.0):
    frames = []
    while (msg := bus.recv(timeout=timeout)) is not None:
        frames.append(msg)
        timeout = 0.0
    return frames


@pytest.fixture
def make_bridge(ros, collect, request):
    """can_bridge on a test-specific virtual channel with extra parameters; (node, pubs, bus, diag)."""
    buses = []

    def make(**overrides):
        channel = f"test_bridge_{os.getpid()}_{request.node.name}"
        # a watchdog window of 25 periods (0.5 s): on a loaded machine a command can reach the node
        # more than the default 3 periods after its stamp, and the bridge never drives on such a one
        params = {"can_interface": "virtual", "can_channel": channel, "watchdog_periods": 25, **overrides}
        bus = open_bus("virtual", channel)      # before the node: it sees every frame the node sends
        buses.append(bus)
        node = ros.add(CanBridgeNode(context=ros.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()]))
        test = ros.node("bridge_test")
        pubs = {n: qos.publisher(test, n) for n in (qos.WHEEL_CMD, qos.SPEED_CMD)}
        diag = collect(test, qos.DIAGNOSTICS)
        for p in pubs.values():
            ros.wait_matched(p)
        return node, pubs, bus, diag

    yield make
    for bus in buses:
        bus.shutdown()


@pytest.fixture
def bridge(make_bridge):
    return make_bridge()


def _command(ros, pubs, node, angles=ANGLES, speed=(2.0, 1.0, 0.0)):
    """A speed command and then, once the bridge has it, a wheel command of the same stamp (now)."""
    t_ns = ros.now_ns()
    pubs[qos.SPEED_CMD].publish(cv.vector3_msg(cv.stamp_from_ns(t_ns), *speed))
    assert ros.spin_until(lambda: node.speed is not None and node.speed[0] == t_ns, 10.0)
    pubs[qos.WHEEL_CMD].publish(cv.joint_state_msg(cv.stamp_from_ns(t_ns), NAMES, angles, np.zeros(8)))
    ros.spin_for(0.05)


def test_bridge_sends_one_valid_cycle_per_wheel_command(ros, bridge):
    node, pubs, bus, _ = bridge
    ecu = SteeringEcu(4)
    _command(ros, pubs, node)
    frames = _drain(bus, 1.0)
    # one cycle for the command; any later cycles are the watchdog's held safe-stop cycles
    assert [f.arbitration_id for f in frames] == [0x100, 0x101, 0x102, 0x103, 0x120] * (len(frames) // 5)
    assert all(decode_frame(f).safe_stop for f in frames[9::5])
    assert not decode_frame(frames[4]).safe_stop
    frames = frames[:5]
    for f in frames:
        assert ecu.feed(f, 1.0)
    assert ecu.state is EcuState.OK
    np.testing.assert_allclose(ecu.wheel_angles, ANGLES, atol=math.radians(0.005))
    cmd = ecu.command()
    assert (cmd.speed_mps, cmd.accel_limit_mps2, cmd.safe_stop) == pytest.approx((2.0, 1.0, False))


def test_bridge_drops_nan_and_requests_safe_stop_without_fresh_speed(ros, bridge):
    node, pubs, bus, _ = bridge
    _command(ros, pubs, node, angles=np.full(8, np.nan))
    assert node.drops.counts["malformed wheel_cmd"] == 1 and _drain(bus) == []
    # wheel command whose speed command is 1 s older (beyond the watchdog window): SafeStopReq
    now = ros.now_ns()
    pubs[qos.SPEED_CMD].publish(cv.vector3_msg(cv.stamp_from_ns(now - NS), 2.0, 1.0, 0.0))
    ros.spin_for(0.05)
    pubs[qos.WHEEL_CMD].publish(cv.joint_state_msg(cv.stamp_from_ns(now), NAMES, ANGLES, np.zeros(8)))
    ros.spin_for(0.05)
    drive = [decode_frame(f) for f in _drain(bus, 1.0) if f.arbitration_id == 0x120]
    assert drive and drive[0].safe_stop and drive[0].speed_mps == 0.0


def test_bridge_holds_angles_with_safe_stop_when_commands_stop_and_reports_the_ecu(ros, bridge, diags):
    node, pubs, bus, diag = bridge
    _command(ros, pubs, node)
    _drain(bus, 1.0)
    ros.spin_for(1.0)                        # no wheel_cmd for 1 s >> the 0.5 s window
    frames = _drain(bus)
    drive = [decode_frame(f) for f in frames if f.arbitration_id == 0x120]
    assert len(drive) >= 5 and all(d.safe_stop and d.speed_mps == 0.0 for d in drive)
    held = SteeringEcu(4)
    for f in frames:
        held.feed(f, 0.0)
    np.testing.assert_allclose(held.wheel_angles, ANGLES, atol=math.radians(0.005))
    assert ros.spin_until(lambda: any(level_of(s) == ERROR and "stale" in s.message
                                      for s in diags(diag, "can_bridge")), 3.0)
    ecu = SteeringEcu(4)
    bus.send(ecu.status_message())           # the ECU's heartbeat is read back and reported
    assert ros.spin_until(lambda: any(status_values(s).get("ecu_state") == "WAITING"
                                      for s in diags(diag, "can_bridge")), 3.0)


def test_bridge_never_drives_on_late_wheel_commands_and_keeps_safe_stop_at_the_period(ros, bridge, diags):
    """Issue 11 item 2: wheel commands 0.3 s late became drive cycles between SafeStopReq ones.
    Here 1 s late, beyond the fixture's 0.5 s window (best effort, depth 1: some may be overwritten
    before the node takes them, so the test counts what it took)."""
    node, pubs, bus, diag = bridge
    _command(ros, pubs, node)
    _drain(bus, 1.0)
    cycles, safe, start_ns = node.cycles, node.safe_cycles, ros.now_ns()
    for _ in range(10):
        now = ros.now_ns()
        pubs[qos.SPEED_CMD].publish(cv.vector3_msg(cv.stamp_from_ns(now), 2.0, 1.0, 0.0))
        pubs[qos.WHEEL_CMD].publish(cv.joint_state_msg(cv.stamp_from_ns(now - NS), NAMES, -ANGLES,
                                                       np.zeros(8)))
        ros.spin_for(0.02)
    assert ros.spin_until(lambda: node.stale_refused >= 1, 5.0)
    assert ros.spin_until(lambda: node.watchdog.is_stale, 5.0)   # the window ran out: SafeStopReq
    ros.spin_for(0.1)
    elapsed = (ros.now_ns() - start_ns) / NS
    frames = _drain(bus)
    drive = [decode_frame(f) for f in frames if f.arbitration_id == 0x120]
    assert drive and all(d.safe_stop and d.speed_mps == 0.0 for d in drive)
    held = SteeringEcu(4)
    for f in frames:
        held.feed(f, 0.0)
    np.testing.assert_allclose(held.wheel_angles, ANGLES, atol=math.radians(0.005))   # the old angles held
    # one SafeStopReq cycle per watchdog tick at most: no command adds cycles of its own
    assert node.cycles - cycles == node.safe_cycles - safe <= elapsed / node.p["control_period"] + 2
    assert ros.spin_until(lambda: any(level_of(s) == ERROR and int(status_values(s).get("stale_refused", 0)) >= 1
                                      for s in diags(diag, "can_bridge")), 3.0)


def _drive_frames(bus):
    return [decode_frame(f) for f in _drain(bus) if f.arbitration_id == 0x120]


def test_bridge_drives_again_only_after_a_rearm_run_of_fresh_commands(ros, bridge):
    """A fault campaign run with 10 % of /odom dropped put 2 drive cycles between SafeStopReq ones:
    after its own stale trip the bridge drove on the first fresh command. Now the first
    rearm_periods - 1 fresh commands after a trip are answered with SafeStopReq (held angles)."""
    node, pubs, bus, _ = bridge
    _command(ros, pubs, node)
    assert ros.spin_until(lambda: node.watchdog.is_stale, 5.0)   # no command for the window: tripped
    _drain(bus, 0.2)
    answers = []
    for _ in range(node.p["rearm_periods"] + 1):
        cycles = node.cycles
        _command(ros, pubs, node, angles=-ANGLES)
        assert ros.spin_until(lambda: node.cycles > cycles, 5.0)
        answers.append(_drive_frames(bus)[-1])
    assert all(d.safe_stop and d.speed_mps == 0.0 for d in answers[:node.p["rearm_periods"] - 1])
    assert not answers[-2].safe_stop and not answers[-1].safe_stop and answers[-1].speed_mps == pytest.approx(2.0)


def test_a_trip_soon_after_a_recovery_doubles_the_rearm_run(ros, make_bridge, diags):
    """The fault campaign's steer_cmd jitter tripped the bridge every few re-arms: stutter. A trip
    within rearm_window of the last recovery (here 600 s: only the order of events counts) needs
    twice the fresh run, and the diagnostic says the link is intermittent."""
    node, pubs, bus, diag = make_bridge(rearm_window=600.0)
    rearm = node.p["rearm_periods"]

    def answers(n):
        out = []
        for _ in range(n):
            cycles = node.cycles
            _command(ros, pubs, node, angles=-ANGLES)
            assert ros.spin_until(lambda: node.cycles > cycles, 5.0)
            out.append(_drive_frames(bus)[-1].safe_stop)
        return out

    _command(ros, pubs, node)
    for needed in (rearm, 2 * rearm):
        assert ros.spin_until(lambda: node.watchdog.is_stale, 5.0)
        _drain(bus, 0.2)
        assert answers(needed) == [True] * (needed - 1) + [False], needed
    assert node.rearm.escalations == 1
    assert ros.spin_until(lambda: node.watchdog.is_stale, 5.0)
    assert ros.spin_until(lambda: any("intermittent" in s.message and level_of(s) == ERROR
                                      for s in diags(diag, "can_bridge")), 5.0)


@pytest.mark.parametrize("speed, why", [
    ((25.0, 1.0, 0.0), "speed_mps = 25"),                 # beyond DriveCmd.SpeedRef (+-20 m/s)
    ((5.0, 12.0, 0.0), "accel_limit_mps2 = 12"),          # beyond DriveCmd.AccelLimit (10 m/s^2)
    ((0.0, 15.0, 1.0), "accel_limit_mps2 = 15"),          # the tracker's safe stop with a large deceleration
])
def test_bridge_refuses_unencodable_commands_with_safe_stop_at_the_normal_rate(ros, make_bridge, diags, speed, why):
    """Issue 11 item 6: the bridge went silent (WARN only) on commands it could not encode. A 10 s
    watchdog: a stale trip during the pause below would answer the next commands by its re-arm run
    before they reach the encoder (a race on a loaded machine, not what this test is about)."""
    node, pubs, bus, diag = make_bridge(watchdog_periods=500)
    _command(ros, pubs, node)                       # a good cycle first: angles to hold
    _drain(bus, 1.0)
    for k in range(5):
        before = node.cycles
        _command(ros, pubs, node, angles=-ANGLES, speed=speed)
        assert ros.spin_until(lambda: node.cycles > before, 5.0)
        drive = _drive_frames(bus)
        assert drive and all(d.safe_stop and d.speed_mps == 0.0 and d.accel_limit_mps2 == pytest.approx(2.0)
                             for d in drive)
    assert node.refused == 5, dict(node.drops.counts)
    assert ros.spin_until(lambda: any(level_of(s) == ERROR and "refused" in s.message and why in s.message
                                      for s in diags(diag, "can_bridge")), 3.0)


def test_bridge_refuses_a_safe_deceleration_the_dbc_cannot_carry(ros):
    with pytest.raises(ValueError, match=r"safe_deceleration: 12.0: in \(0, 10\]"):
        CanBridgeNode(context=ros.context, parameter_overrides=[
            Parameter("can_channel", value=f"test_decel_{os.getpid()}"), Parameter("safe_deceleration", value=12.0)])


def test_hil_refuses_a_speed_the_can_link_cannot_carry(tmp_path, capsys):
    """Issue 11 item 6: `awoisv-hil --speed 25` ran at 0.04x until the wall timeout."""
    rc = runner.main(["--scenario", "case1", "--speed", "25", "--can", "inprocess", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "25 m/s exceeds" in err and "+-20 m/s" in err and "SpeedRef" in err
    assert list(tmp_path.iterdir()) == []


def test_bridge_keeps_every_command_cycle_under_a_bus_flood_and_reports_it(ros, make_bridge, diags):
    """Issue 11 item 15: a 30k frames/s flood starved can_bridge to a third of its cycles."""
    node, pubs, bus, diag = make_bridge(max_rx_frames=50)
    flood = open_bus("virtual", node.p["can_channel"])
    status = SteeringEcu(4).status_message()
    frames = [can.Message(arbitration_id=0x7E0, is_extended_id=False, data=bytes(8)), status]
    try:
        for k in range(20):
            for i in range(600):                       # 20 ms of a 30k frames/s flood per command period
                flood.send(frames[i % 50 == 0])
            before = node.cycles
            _command(ros, pubs, node)
            assert ros.spin_until(lambda: node.cycles > before, 10.0)
        assert node.cycles - node.safe_cycles == 20    # every command cycle was sent (the rest: watchdog)
        sent = [f for f in _drain(bus) if f.arbitration_id == 0x120]
        assert len(sent) >= 20 and not decode_frame(sent[0]).safe_stop
        assert node.rx_bound_hits >= 1 and node.rx_frames <= 50 * (node.rx_bound_hits + 1)
        assert node.rx_ignored >= node.rx_frames - node.ecu_frames
        assert ros.spin_until(lambda: any(level_of(s) == WARN and "bus flood" in s.message
                                          for s in diags(diag, "can_bridge")), 3.0)
    finally:
        flood.shutdown()


def test_bridge_secoc_frames_pass_only_the_ecu_with_its_key(ros, make_bridge, tmp_path):
    key_file = write_key_file(tmp_path / "can.key")
    node, pubs, bus, _ = make_bridge(can_security="secoc", can_key_file=str(key_file))
    good, wrong = SteeringEcu(4, security=SecOc(load_key(key_file))), SteeringEcu(4, security=SecOc(bytes(16)))
    for k in range(3):
        before = node.cycles
        _command(ros, pubs, node)
        assert ros.spin_until(lambda: node.cycles > before, 5.0)
    frames = [f for f in _drain(bus) if f.arbitration_id in range(0x100, 0x104) or f.arbitration_id == 0x120]
    for f in frames:
        good.feed(f, 0.0)
        wrong.feed(f, 0.0)
    assert good.state in (EcuState.OK, EcuState.SAFE_STOP)   # SAFE_STOP: the watchdog's held cycles
    assert good.counters.bad_mac == 0 and good.counters.accepted == len(frames)
    assert wrong.state is EcuState.FAULT and wrong.fault is EcuFault.AUTHENTICATION


def test_bridge_rejects_a_bad_key_file(ros, tmp_path):
    (tmp_path / "bad.key").write_text("not a key\n")
    with pytest.raises(ValueError, match="bad.key: expected 32 hex digits"):
        CanBridgeNode(context=ros.context, parameter_overrides=[
            Parameter("can_channel", value=f"test_key_{os.getpid()}"), Parameter("can_security", value="secoc"),
            Parameter("can_key_file", value=str(tmp_path / "bad.key"))])


@pytest.fixture
def plant(ros, collect, request):
    channel = f"test_plant_{os.getpid()}_{request.node.name}"
    node = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=[
        Parameter("can_interface", value="virtual"), Parameter("can_channel", value=channel),
        Parameter("startup_timeout", value=0.0), Parameter("settle_time", value=0.0),
        Parameter("lockstep_timeout", value=0.25), Parameter("scenario", value="case1")]))
    test = ros.node("plant_test")
    outs = {n: collect(test, n) for n in (qos.ODOM, qos.CLOCK, qos.GROUND_TRUTH, qos.DIAGNOSTICS)}
    bus = open_bus("virtual", channel)
    yield node, outs, bus
    bus.shutdown()


def test_plant_lock_step_rejects_bad_frames_and_times_out_to_the_safe_state(ros, plant, diags):
    node, outs, bus, = plant
    sender = SteeringCommandSender(bus, 4)
    # lock-step: each command cycle advances the plant by exactly one period
    assert ros.spin_until(lambda: len(outs[qos.ODOM]) >= 1, 10.0)

    def cycle():  # like the tracker: one command cycle per odometry sample
        n = len(outs[qos.ODOM])
        sender.send(np.zeros(8), 4.0, 1.0)
        assert ros.spin_until(lambda: len(outs[qos.ODOM]) > n, 5.0)

    cycle()
    cycle()                                          # start-up (discovery) is over
    ticks0, missed0 = node.ticks, node.missed
    for _ in range(20):
        cycle()
    stats = node.stats()
    assert stats["ecu_state"] == "OK" and stats["timeouts"] == 0
    assert stats["ticks"] - ticks0 == 20 and stats["missed_periods"] == missed0
    # bad checksum and a repeated counter are rejected and counted
    good = AwoisvCodec(4).encode_drive(4.0, 1.0, True, False)
    bad = can.Message(arbitration_id=good.arbitration_id, data=bytes(good.data[:7]) + bytes([good.data[7] ^ 0xFF]),
                      is_extended_id=False)
    bus.send(bad)
    frames = sender.codec.encode_cycle(np.zeros(8), 4.0, 1.0, True, False)
    for f in frames:
        bus.send(f)
    bus.send(frames[0])                      # replay: same counter again
    ros.spin_for(0.3)
    stats = node.stats()
    assert stats["bad_checksum"] == 1 and stats["bad_counter"] >= 1
    # sender silent: periods are dropped after lockstep_timeout, the ECU times out (3 periods) and
    # the plant decelerates with the wheels held
    v_before = outs[qos.GROUND_TRUTH].last.twist.twist.linear.x
    assert ros.spin_until(lambda: node.stats()["ecu_state"] == "TIMEOUT_SAFE_STOP", 5.0)
    assert ros.spin_until(lambda: any(level_of(s) == ERROR and "timeout" in s.message
                                      for s in diags(outs[qos.DIAGNOSTICS], "plant_simulator")), 5.0)
    ros.spin_for(1.5)
    assert node.stats()["missed_periods"] - missed0 >= 4
    assert outs[qos.GROUND_TRUTH].last.twist.twist.linear.x < v_before
    t_clock = [m.clock.sec + 1e-9 * m.clock.nanosec for m in outs[qos.CLOCK].msgs]
    assert np.all(np.diff(t_clock) > 0) and np.allclose(np.diff(t_clock), 0.02)


def test_plant_real_time_records_each_missed_period_with_its_timing(ros, collect, request, tmp_path):
    channel = f"test_plant_rt_{os.getpid()}_{request.node.name}"
    stats_file = tmp_path / "plant_stats.json"
    node = PlantSimulatorNode(context=ros.context, parameter_overrides=[
        Parameter("can_interface", value="virtual"), Parameter("can_channel", value=channel),
        Parameter("time_mode", value="realtime"), Parameter("startup_timeout", value=0.0),
        Parameter("settle_time", value=0.0), Parameter("scenario", value="case1"),
        Parameter("stats_file", value=str(stats_file))])
    ros.add(node)
    odom = collect(ros.node("plant_rt_test"), qos.ODOM)
    bus = open_bus("virtual", channel)
    sender = SteeringCommandSender(bus, 4)
    try:
        for _ in range(25):                        # answer each state at once, like the tracker
            n = len(odom)
            assert ros.spin_until(lambda: len(odom) > n, 2.0)
            sender.send(np.zeros(8), 2.0, 1.0)
        missed0, events0 = node.missed, len(node.timing_events)
        ros.spin_for(0.5)                          # the sender falls silent: every period is missed
        advance, stalled = node._advance, []

        def stall_once(*args):                     # one integration takes 3 periods: a plant stall
            if not stalled:
                stalled.append(time.sleep(0.06))
            advance(*args)

        node._advance = stall_once
        assert ros.spin_until(lambda: node.grid.skipped >= 1, 3.0)
    finally:
        bus.shutdown()
    node.close()
    silent = [e for e in node.timing_events[events0:] if e["missed"]]
    assert node.missed - missed0 >= 15 and len(silent) >= node.missed - missed0 - 1
    assert all(e["cycle_after_publish_ms"] is None and e["publish_late_ms"] >= 0.0 for e in silent)
    assert any(e["next_tick_late_ms"] > 20.0 for e in node.timing_events[events0:])   # the stall
    assert np.all(np.diff([e["tick"] for e in silent]) >= 1) and np.all(np.diff([e["stamp_ns"] for e in silent]) > 0)
    answered = [e for e in node.timing_events[:events0] if e["cycle_after_publish_ms"] is not None]
    assert all(0.0 < e["cycle_after_publish_ms"] for e in answered)
    written = json.loads(stats_file.read_text())
    assert written["missed_periods"] == node.missed
    assert len(written["timing_events"]) == len(node.timing_events)


def test_plant_topic_mode_steps_per_wheel_command_and_times_out(ros, collect, diags):
    node = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=[
        Parameter("command_source", value="topic"), Parameter("startup_timeout", value=0.0),
        Parameter("settle_time", value=0.0), Parameter("lockstep_timeout", value=0.25),
        Parameter("scenario", value="case1")]))
    test = ros.node("plant_topic_test")
    pubs = {n: qos.publisher(test, n) for n in (qos.WHEEL_CMD, qos.SPEED_CMD)}
    odom = collect(test, qos.ODOM)
    diag = collect(test, qos.DIAGNOSTICS)
    for p in pubs.values():
        ros.wait_matched(p)
    assert ros.spin_until(lambda: len(odom) >= 1, 10.0)

    def cycle():
        n = len(odom)
        stamp = odom.last.header.stamp
        pubs[qos.SPEED_CMD].publish(cv.vector3_msg(stamp, 4.0, 1.0, 0.0))
        pubs[qos.WHEEL_CMD].publish(cv.joint_state_msg(stamp, NAMES, np.full(8, 0.05), np.zeros(8)))
        assert ros.spin_until(lambda: len(odom) > n, 5.0)

    for _ in range(3):
        cycle()
    ticks0, missed0 = node.ticks, node.missed
    for _ in range(10):
        cycle()
    assert (node.ticks - ticks0, node.missed - missed0) == (10, 0)
    assert node.stats()["ecu_state"] == "OK"
    assert ros.spin_until(lambda: node.stats()["ecu_state"] == "TIMEOUT_SAFE_STOP", 5.0)
    assert ros.spin_until(lambda: any(level_of(s) == ERROR for s in diags(diag, "plant_simulator")), 5.0)
    assert node.link.timeouts == 1


def test_sim_time_recorder_reports_its_matched_topics_before_the_clock_runs(ros, collect, diags, tmp_path):
    """In sim time /clock only runs once the plant starts, and the plant waits for this status: it
    must go out periodically on the steady clock, not only once when the matched set changes."""
    topic = "/awoisv/steer_cmd"
    ros.add(RecorderNode(context=ros.context, parameter_overrides=[
        Parameter("use_sim_time", value=True), Parameter("diagnostics_period", value=0.3),
        Parameter("bag_path", value=str(tmp_path / "bag")), Parameter("topics", value=[topic])]))
    test = ros.node("sim_recorder_test")
    qos.publisher(test, topic)
    diag = collect(test, qos.DIAGNOSTICS)
    assert ros.spin_until(lambda: sum(status_values(st).get("matched_topics") == topic
                                      for st in diags(diag, "recorder")) >= 3, 10.0)


def test_plant_start_waits_until_the_recorder_has_matched_each_topic(ros, tmp_path):
    """The graph shows a publisher and the recorder's subscription, but they do not match (a
    volatile publisher, a transient-local subscription): the plant waits until the recorder reports
    the topic matched."""
    topic = "/awoisv/reference_path"
    node = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=[
        Parameter("can_interface", value="virtual"), Parameter("can_channel", value=f"test_wait_{os.getpid()}"),
        Parameter("startup_timeout", value=30.0), Parameter("settle_time", value=0.0),
        Parameter("wait_for_topics", value=[topic]), Parameter("wait_for_recorder", value=True),
        Parameter("min_odom_subscribers", value=0), Parameter("scenario", value="case1")]))
    recorder = ros.add(RecorderNode(context=ros.context, parameter_overrides=[
        Parameter("bag_path", value=str(tmp_path / "bag")), Parameter("topics", value=[topic])]))
    test = ros.node("wait_test")
    test.create_publisher(qos.TOPICS[topic].msg_class, topic, 1)          # volatile: no match
    assert ros.spin_until(lambda: node.count_subscribers(topic) == 1 and node.count_publishers(topic) == 1, 10.0)
    ros.spin_for(1.0)
    assert recorder.matched == () and node.recorder_matched == frozenset()
    assert not node._graph_ready() and node.ticks == 0
    qos.publisher(test, topic)                                             # latched, as in the table
    assert ros.spin_until(lambda: node.ticks > 0, 10.0)
    assert recorder.matched == (topic,) and node.recorder_matched == {topic}


def test_plant_secoc_accepts_its_key_and_goes_safe_on_a_forged_frame(ros, collect, diags, request, tmp_path):
    key_file = write_key_file(tmp_path / "can.key")
    channel = f"test_plant_secoc_{os.getpid()}_{request.node.name}"
    node = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=[
        Parameter("can_interface", value="virtual"), Parameter("can_channel", value=channel),
        Parameter("startup_timeout", value=0.0), Parameter("settle_time", value=0.0),
        Parameter("lockstep_timeout", value=0.25), Parameter("scenario", value="case1"),
        Parameter("can_security", value="secoc"), Parameter("can_key_file", value=str(key_file))]))
    test = ros.node("plant_secoc_test")
    odom, diag = collect(test, qos.ODOM), collect(test, qos.DIAGNOSTICS)
    bus = open_bus("virtual", channel)
    try:
        sender = SteeringCommandSender(bus, 4, security=SecOc(load_key(key_file)))
        assert ros.spin_until(lambda: len(odom) >= 1, 10.0)
        for _ in range(10):
            n = len(odom)
            sender.send(np.zeros(8), 4.0, 1.0)
            assert ros.spin_until(lambda: len(odom) > n, 5.0)
        assert node.stats()["ecu_state"] == "OK" and node.stats()["bad_mac"] == 0
        forged = SteeringCommandSender(bus, 4, security=SecOc(bytes(16)))   # another key
        forged.send(np.zeros(8), 15.0, 5.0)
        assert ros.spin_until(lambda: node.stats()["ecu_state"] == "FAULT", 5.0)
        assert node.stats()["ecu_fault"] == "AUTHENTICATION" and node.stats()["bad_mac"] >= 1
        assert node.link.command(0.0).safe_stop and node.link.command(0.0).speed_mps == 0.0
        assert ros.spin_until(lambda: any(level_of(s) == ERROR and "AUTHENTICATION" in s.message
                                          for s in diags(diag, "plant_simulator")), 5.0)
    finally:
        bus.shutdown()
