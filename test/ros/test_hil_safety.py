"""HIL runner under faults (issue 11 items 1, 10, 11): a bogus 'finished' fails the run, one
odometry sample stamped 1 h ahead does not end the run early, a SIGKILLed run's shared-memory files
are removed at the next start (never a live process's), the summary is written as the run goes,
SIGTERM during start-up stops the run cleanly and fails it. Skipped unless AWOISV_PRIVATE_NETNS=1."""
import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(os.environ.get("AWOISV_PRIVATE_NETNS") != "1",
                                reason="multi-process ROS test: needs a private network namespace")

pytest.importorskip("rclpy")

from hil_process import LINE_TIMEOUT, Runner, run_dir_of  # noqa: E402

from awoisv_ros.hil.processes import (  # noqa: E402
    RUN_REGISTRY,
    SHM_DIR,
    ShmTracker,
    _in_use,
    _lock_held,
    _mapped_shm,
    clean_dead_runs,
)
from awoisv_ros.hil.runner import HilOptions, finish_failure, run_hil  # noqa: E402


def test_finish_report_is_checked_against_the_scenario_end_and_the_runners_clock():
    assert finish_failure({"s": "100.0", "t": "20.0"}, stop_s=100.0, end_t=84.0, run_time=20.1) == ""
    assert finish_failure({"s": "3.0", "t": "84.0"}, stop_s=100.0, end_t=84.0, run_time=84.0) == ""
    # the fault campaign's run: 'finished' after 5 s, t from a stamp 1 h ahead
    assert "run's clock is at 5.00 s" in finish_failure({"s": "12.0", "t": "3605.0"}, 100.0, 84.0, 5.0)
    assert "before the scenario's end" in finish_failure({"s": "12.0", "t": "5.0"}, 100.0, 84.0, 5.0)
    assert finish_failure({}, 100.0, 84.0, 5.0)


def _bad_odometry(domain: int, started: threading.Event, done: list):
    """Publish a few /odom samples stamped 1 h ahead of the run's odometry (in its own rclpy
    context), once the publisher has matched path_preprocessor, wheel_angles and the recorder: /odom
    is best effort with depth 1, so one sample may be overwritten before a node takes it."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from awoisv_ros.nodes import conversions as cv
    from awoisv_ros.nodes import qos

    context = rclpy.Context()
    rclpy.init(args=[], context=context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("bad_odom", context=context)
        first = []
        node.create_subscription(qos.TOPICS[qos.ODOM].msg_class, qos.ODOM, first.append, qos.HIGH_RATE)
        pub = qos.publisher(node, qos.ODOM)
        started.set()
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + LINE_TIMEOUT
        while (len(first) < 50 or pub.get_subscription_count() < 3) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)   # 1 s into the run and matched
        sent_at = len(first)
        while len(done) < 5 and time.monotonic() < deadline:   # one every 5 samples of the run
            executor.spin_once(timeout_sec=0.1)
            if len(first) >= sent_at + 5:
                msg, sent_at = first[-1], len(first)
                stamp = cv.ns_from_stamp(msg.header.stamp) + 3600 * 10**9
                msg.header.stamp = cv.stamp_from_ns(stamp)
                pub.publish(msg)
                done.append(stamp)
    finally:
        rclpy.try_shutdown(context=context)


def test_odometry_samples_an_hour_ahead_do_not_end_the_run(tmp_path):
    """Used to: after one such sample every later one was dropped, all nodes OK, CAN silent,
    'finished' exit 0 after 5 s."""
    domain, started, done = 94, threading.Event(), []
    thread = threading.Thread(target=_bad_odometry, args=(domain, started, done), daemon=True)
    thread.start()
    assert started.wait(LINE_TIMEOUT)
    result = run_hil(HilOptions(scenario="case3", duration=4.0, out=str(tmp_path), domain_id=domain,
                                can="inprocess", report=False, timeout=LINE_TIMEOUT), log=lambda *a: None)
    thread.join(LINE_TIMEOUT)
    assert len(done) == 5, "the bad samples were not published"
    assert result.ok and result.finished and result.failure == "", (result.failure, result.errors)
    # sim time: a period is missed only when no command came within lockstep_timeout (0.5 s wall).
    # /odom is best effort, depth 1: a bad sample arriving before a node took the real one replaces
    # it, so each bad sample may cost that one period, never more (the old fault: every period after)
    assert result.sim_time_s >= 4.0 and result.plant["missed_periods"] <= len(done), result.plant
    log = (Path(result.run_dir) / "logs" / "path_preprocessor.log").read_text()
    assert "odometry stamp refused" in log
    summary = json.loads((Path(result.run_dir) / "hil_summary.json").read_text())
    assert summary["status"] == "finished"


def _dead(pid: int) -> bool:
    """Process gone or a zombie (its parent, the killed runner, cannot reap it)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except OSError:
        return True


def test_sigkilled_run_leaves_a_summary_and_its_shm_files_go_at_the_next_start(tmp_path):
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import String

    # a live DDS participant of someone else on this machine: its files must survive the clean-up
    context = rclpy.Context()
    rclpy.init(args=[], context=context, domain_id=95, signal_handler_options=SignalHandlerOptions.NO)
    try:
        before = _mapped_shm(os.getpid())   # earlier tests in this process may map files already
        bystander = rclpy.create_node("bystander", context=context)
        bystander.create_publisher(String, "/x", 1)
        live_files = {n for n in _mapped_shm(os.getpid()) - before if "fastrtps" in n}
        assert live_files, "the bystander maps no Fast DDS file: nothing to protect"
        runner = Runner(tmp_path, 96, "--duration", "60")
        runner.wait_line("running (first plant state received)")
        run_dir = run_dir_of(runner)
        summary = json.loads((run_dir / "hil_summary.json").read_text())
        assert summary["status"] == "running" and summary["pid"] == runner.popen.pid
        record = json.loads((RUN_REGISTRY / f"{runner.popen.pid}.json").read_text())
        # the runner's own participant (its monitor) is in the record too: the fault campaign's
        # runner_sigkill class left those two files behind
        runner_files = {n for n in _mapped_shm(runner.popen.pid) if "fastrtps" in n}
        assert runner_files and runner_files <= set(record["shm"]), (runner_files, record["shm"])
        for pid, _ in record["pids"]:   # SIGKILL every process of the run, the nodes first
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        runner.popen.kill()
        runner.rest()
        for pid, _ in record["pids"]:
            while not _dead(pid):
                time.sleep(0.05)   # bounded by the kernel ending a SIGKILLed process
        record = json.loads((RUN_REGISTRY / f"{runner.popen.pid}.json").read_text())
        left = [n for n in record["shm"] if (SHM_DIR / n).exists()]
        assert left, "the killed run left no shared-memory files: nothing to test"
        # a port segment the run also mapped may belong to a live participant (this process's
        # earlier tests): its group (segment, _el lock file, sem.*_mutex) stays, by design, when a
        # live process maps a member or holds the lock; every other file the run left goes
        in_use = _in_use()
        orphaned = [n for n in left if not in_use.intersection(ShmTracker._group(n))
                    and not _lock_held(ShmTracker._group(n)[1])]
        assert orphaned, "every file the killed run left is in use by a live process: nothing to test"
        removed = clean_dead_runs()
        assert set(orphaned) <= set(removed)
        assert all((SHM_DIR / n).exists() for n in live_files)    # the live participant's files stay
        assert not (RUN_REGISTRY / f"{runner.popen.pid}.json").exists()
        summary = json.loads((run_dir / "hil_summary.json").read_text())
        assert summary["status"] == "aborted" and "runner died" in summary["failure"]
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize("sig, point", [(signal.SIGTERM, "run dir"), (signal.SIGINT, "running (first")])
def test_signal_to_the_runner_stops_the_run_cleanly_and_fails_it(tmp_path, sig, point):
    runner = Runner(tmp_path, 97, "--duration", "60")
    runner.wait_line(point)
    run_dir = run_dir_of(runner)
    runner.popen.send_signal(sig)
    code, out = runner.rest()
    assert code == 1 and "Traceback" not in out, out
    assert f"FAILED: interrupted by {sig.name}" in out
    summary = json.loads((run_dir / "hil_summary.json").read_text())
    assert summary["status"] == "failed" and "interrupted" in summary["failure"]
    for entry in os.listdir("/proc"):   # no orphans
        if entry.isdigit():
            try:
                assert str(run_dir).encode() not in Path(f"/proc/{entry}/cmdline").read_bytes()
            except OSError:
                continue
