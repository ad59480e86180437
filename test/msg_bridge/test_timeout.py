"""The one command-timeout rule (msg_bridge.timeout) on an injected clock."""
from msg_bridge.codec import EcuState
from msg_bridge.timeout import CommandTimeout


def test_waiting_until_fresh_then_ok_then_timeout_counted_once():
    rule = CommandTimeout(0.06, 5)
    assert rule.fresh(1.0, None) is False and rule.state is EcuState.WAITING
    assert rule.update(False, False) is False and rule.state is EcuState.WAITING   # never fresh: no timeout
    rule.update(True, False)
    assert rule.state is EcuState.OK
    assert rule.fresh(1.06, 1.0) and not rule.fresh(1.0601, 1.0)
    assert rule.update(False, False) is True and rule.state is EcuState.TIMEOUT_SAFE_STOP
    assert rule.update(False, False) is False and rule.timeouts == 1


def test_rearm_needs_a_run_of_cycles_and_a_break_restarts_it():
    rule = CommandTimeout(0.06, 5)
    rule.update(True, False)
    rule.update(False, False)                      # timed out
    for k in range(4):
        rule.cycle(continuous=k > 0)
        rule.update(True, False)
        assert rule.state is EcuState.TIMEOUT_SAFE_STOP, k   # 1..4 cycles: still held
    rule.break_run()                                # a bad frame
    for k in range(5):
        rule.cycle(continuous=k > 0)
        rule.update(True, False)
    assert rule.run == 5 and rule.state is EcuState.OK


def test_the_commands_own_stop_request_is_safe_stop():
    rule = CommandTimeout(0.06, 5)
    rule.update(True, True)
    assert rule.state is EcuState.SAFE_STOP
    rule.update(True, False)
    assert rule.state is EcuState.OK
