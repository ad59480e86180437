"""`awoisv-hil`: one-command HIL run: every node its own process, scenario to the end, bag, report.

Sim-time mode (default) runs the plant in lock-step, faster than real time when the loop is;
`--realtime` runs the 50 Hz wall-clock loop. The runner starts the nodes with config/nodes.yaml,
config/mpc.yaml and a generated overrides file, waits for path_preprocessor to report
'finished' (or `--duration` s of scenario time), stops the plant, the tracker and the recorder in
that order (SIGINT, then SIGTERM, then SIGKILL), removes the shared-memory files its processes
left, and writes the report (awoisv_ros.bag.report) into the run directory. A process that dies
during the run is reported on /diagnostics and in hil_summary.json; the others keep their safe
state (watchdogs, ECU timeout) until the runner stops them. Traffic isolation: hil/isolation.py.

A run passes only when it reached the scenario's end: path_preprocessor's 'finished' is checked
against the scenario's stop rule and the runner's own clock (a bad stamp cannot end a run early);
a run that stopped before (wall timeout, dead process, SIGINT/SIGTERM, a bogus finish) fails with
`status: failed` and the reason in hil_summary.json and a non-zero exit code. hil_summary.json is
written at the start, replaced atomically about once a second while the run lasts and finally at
the end. SIGINT/SIGTERM at any moment (also while the processes start) stop the run in order. At
start the runner removes what dead earlier runs left in /dev/shm (processes.clean_dead_runs).
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import signal
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import yaml

from msg_bridge import DEFAULT_UDP_GROUP, SPEED_REF_LIMIT_MPS

from ..config_check import ConfigError
from ..nodes.params import check_params_files, mpc_file, nodes_file
from ..progress import ScenarioProgress
from ..resources import describe
from . import isolation, pm_qos, two_hosts
from .processes import RUN_REGISTRY, ProcessGroup, ShmTracker, clean_dead_runs, scheduling, write_json_atomic

TRACKER = ("path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge")
# Real time: extra nice increments of the processes that are not the device under test. On a HIL
# bench the vehicle model runs on its own real-time target and the logger on the host; here they
# share two cores with the tracker, so the scheduler favours the tracker's odometry -> CAN chain.
BACKGROUND_NICENESS = {"recorder": 10, "plant_simulator": 5}
# Real time: the tracker's processes run under SCHED_FIFO at this priority when permitted (root
# or an RLIMIT_RTPRIO), the standard set-up of a real-time control loop on Linux. Measured here
# (composed, 40 s): without it the plant's CAN reader thread, woken by each command frame,
# preempted the tracker between its five sends (0.43 ms median for the sends, 0.16 ms with it).
TRACKER_RT_PRIORITY = 10
# ... and the plant simulator below it (when the tracker runs under SCHED_FIFO): it stands in for
# the vehicle model's own real-time target, so the runner, the recorder and other normal tasks do
# not delay its 50 Hz publication (a late state shortens the tracker's period at the ECU).
PLANT_RT_PRIORITY = 5
START_ORDER = ("recorder", *TRACKER, "plant_simulator")
MODES = ("auto", "netns", "inprocess", "socketcan")


@dataclass
class HilOptions:
    """One HIL run. duration: scenario seconds (None: the scenario's stop rule); can: auto | netns |
    inprocess | socketcan (with can_channel, e.g. vcan0); timeout: wall seconds (None: derived)."""

    scenario: str = "case3"
    controller: str = "ft-ltvmpc"
    speed: float | None = None
    duration: float | None = None
    realtime: bool = False
    out: str = "results/hil"
    can: str = "auto"
    can_channel: str = "vcan0"
    domain_id: int | None = None
    report: bool = True
    compose_tracker: bool = False
    timeout: float | None = None
    failure_grace: float = 3.0
    niceness: int = 0                    # nice increment of the node processes (< 0 needs root)
    low_latency: bool = True             # real time: hold a 0 us CPU wake-up latency request (needs root)
    rt_priority: int = TRACKER_RT_PRIORITY   # real time: SCHED_FIFO priority of the tracker (0: off)
    plant_rt_priority: int | None = None   # real time, tracker under SCHED_FIFO: the plant's (0: off;
                                           # None: PLANT_RT_PRIORITY, or below a lower tracker priority)
    kill: tuple | None = None            # (node, scenario seconds): SIGKILL that node then (tests, demos)
    progress: bool | None = False        # scenario-time bar on stderr (None: only on a terminal)
    node_params: dict = field(default_factory=dict)   # node -> {param: value} extra overrides
    two_hosts: bool = False              # controller and vehicle side on two hosts joined by a veth
                                         # pair (hil/two_hosts.py; needs the private namespace)


@dataclass
class HilResult:
    run_dir: str
    bag: str
    mode: str
    domain_id: int
    finished: bool
    wall_time_s: float
    sim_time_s: float
    exit_codes: dict
    deaths: list
    errors: list
    removed_shm: list       # leftover shared-memory files of our processes that the runner removed
    shm_seen: list          # every shared-memory file our processes mapped
    plant: dict
    cpu_s: dict             # CPU seconds per process from the first control period to the stop
    latency: dict
    metrics: dict | None
    cpu_latency_request: str = "off"   # real time: PM QoS wake-up latency request (hil/pm_qos.py)
    tracker_scheduling: str = "normal"   # real time: what the tracker processes got (SCHED_FIFO n / normal)
    plant_scheduling: str = "normal"     # real time: what the plant's process got
    failure: str = ""                    # why the run did not reach the scenario's end ('' if it did)
    removed_dead_run_shm: list = field(default_factory=list)   # removed at start: left by dead runs
    bag_complete: bool = True            # the recorder finished the bag (metadata.yaml written)
    hosts: int = 1                       # 2: controller and vehicle host joined by a veth pair
    link: dict = field(default_factory=dict)   # two hosts: packets/bytes the controller's end sent, received

    @property
    def ok(self) -> bool:
        return self.finished and not self.deaths and all(c == 0 for c in self.exit_codes.values()) \
            and self.bag_complete

    @property
    def status(self) -> str:
        return "finished" if self.ok else "failed"


# m: path_preprocessor decides on its own projection of the measured pose (noise, its resampled
# path): a finish this close to stop_s is the scenario's end (the demo's came 0.07 m short)
S_SLACK = 1.0


def finish_failure(values: dict, stop_s: float, end_t: float, run_time: float, slack: float = 1.0) -> str:
    """'' when path_preprocessor's 'finished' report (its values s in m, t in s from the first
    odometry) is the scenario's end: s >= stop_s or t >= end_t, and t not more than `slack` s ahead
    of the runner's own scenario clock `run_time` (s); else the reason it is not."""
    try:
        s, t = float(values.get("s", "nan")), float(values.get("t", "nan"))
    except ValueError:
        return f"path_preprocessor reported 'finished' with unreadable values {values}"
    if not (s >= stop_s - S_SLACK or t >= end_t - 1e-6):
        return (f"path_preprocessor reported 'finished' at s = {s:.2f} m, t = {t:.2f} s, before the "
                f"scenario's end (s = {stop_s:.2f} m or t = {end_t:.2f} s)")
    if not t <= run_time + slack:
        return (f"path_preprocessor reported 'finished' at t = {t:.2f} s of odometry time, but the run's "
                f"clock is at {run_time:.2f} s (bad odometry stamps?)")
    return ""


def _save_summary(path: Path, data: dict, log, final: bool = False) -> None:
    """Write the run summary atomically; on an OSError (a full disk) say so, and for the `final`
    summary print it instead, so that it is not lost."""
    try:
        write_json_atomic(path, data)
    except OSError as exc:
        log(f"awoisv-hil: ERROR cannot write {path}: {exc.strerror or exc}"
            + ("; the summary follows" if final else ""))
        if final:
            log(json.dumps(data, indent=2, default=str))


def resolve_mode(requested: str) -> str:
    if requested not in MODES:
        raise ValueError(f"can: {requested!r}; choose from {', '.join(MODES)}")
    if requested == "auto":
        return "netns" if isolation.in_private_netns() else "inprocess"
    if requested == "netns" and not isolation.in_private_netns():
        raise ValueError("can=netns: not inside a private network namespace (run via awoisv-hil's "
                         "re-exec or tools/in_private_netns.sh)")
    return requested


def _groups(mode: str, compose_tracker: bool) -> list[tuple[str, list[str]]]:
    """(process name, nodes) in start order."""
    if mode == "inprocess":
        if compose_tracker:
            return [("recorder", ["recorder"]), ("tracker_plant", [*TRACKER, "plant_simulator"])]
        return [("recorder", ["recorder"]), *[(n, [n]) for n in TRACKER[:-1]],
                ("can_plant", ["can_bridge", "plant_simulator"])]
    if compose_tracker:
        return [("recorder", ["recorder"]), ("tracker", list(TRACKER)), ("plant_simulator", ["plant_simulator"])]
    return [(n, [n]) for n in START_ORDER]


def _can(mode: str, opts: HilOptions) -> tuple[str, str]:
    if mode == "netns":
        return "udp_multicast", DEFAULT_UDP_GROUP
    if mode == "socketcan":
        return "socketcan", opts.can_channel
    return "virtual", f"awoisv_hil_{os.getpid()}"


def overrides(opts: HilOptions, mode: str, run_dir: Path) -> dict:
    sim = not opts.realtime
    iface, channel = _can(mode, opts)
    meta = [f"scenario={opts.scenario}", f"controller={opts.controller}", f"speed={opts.speed or 0.0}",
            f"duration={opts.duration or 0.0}", f"time_mode={'realtime' if opts.realtime else 'sim'}",
            f"can={iface}", f"isolation={mode}"]
    params = {
        "path_preprocessor": {"use_sim_time": sim, "scenario": opts.scenario, "speed": float(opts.speed or 0.0),
                              "duration": float(opts.duration or 0.0),
                              "stats_file": str(run_dir / "path_preprocessor_stats.json") if opts.realtime else ""},
        "mpc_solver": {"use_sim_time": sim, "controller": opts.controller,
                       "stats_file": str(run_dir / "mpc_solver_stats.json") if opts.realtime else ""},
        "wheel_angles": {"use_sim_time": sim,
                         "stats_file": str(run_dir / "wheel_angles_stats.json") if opts.realtime else ""},
        "can_bridge": {"use_sim_time": sim, "can_interface": iface, "can_channel": channel,
                       "stats_file": str(run_dir / "can_bridge_stats.json")},
        "plant_simulator": {"use_sim_time": False, "scenario": opts.scenario, "speed": float(opts.speed or 0.0),
                            "time_mode": "realtime" if opts.realtime else "sim", "can_interface": iface,
                            # /odom: path_preprocessor, wheel_angles, recorder and the runner's monitor;
                            # composed nodes subscribe to each other in-process, invisible on DDS
                            "can_channel": channel, "min_odom_subscribers": 4, "wait_for_recorder": True,
                            "min_topic_subscribers": 1 if opts.compose_tracker else 2,
                            # endpoint matching between the other processes is not visible from the
                            # plant; DDS discovery takes up to ~3 s here under load
                            "settle_time": 2.0,
                            "min_clock_subscribers": 5 if sim else 0, "min_ground_truth_subscribers": 1,
                            "stats_file": str(run_dir / "plant_stats.json")},
        "recorder": {"use_sim_time": sim, "bag_path": str(run_dir / "bag"), "metadata": meta},
    }
    for node, extra in opts.node_params.items():
        params[node].update(extra)
    return {node: {"ros__parameters": values} for node, values in params.items()}


def _argv(nodes: list[str], params_files: list[Path]) -> list[str]:
    head = [sys.executable, "-m", f"awoisv_ros.nodes.{nodes[0]}"] if len(nodes) == 1 else \
        [sys.executable, "-m", "awoisv_ros.nodes.compose", *nodes]
    tail = ["--ros-args"]
    for f in params_files:
        tail += ["--params-file", str(f)]
    return head + tail


class _Monitor:
    """rclpy side of the runner: /diagnostics (finish, errors), /clock, death reports."""

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock

        from ..nodes import qos
        from ..nodes.diagnostics import ERROR, array_msg, level_of, status_msg, status_values

        self._rclpy, self._array, self._status, self._error = rclpy, array_msg, status_msg, ERROR
        from rclpy.signals import SignalHandlerOptions

        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("hil_runner", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.finished = False
        self.finish_values: dict = {}
        self.sim_time = 0.0
        self.odom_seen = False
        self.first_odom_wall: float | None = None
        self.errors: dict[str, str] = {}

        def on_diag(msg):
            for st in msg.status:
                if st.name.startswith("path_preprocessor") and st.message == "finished" and not self.finished:
                    self.finished, self.finish_values = True, status_values(st)
                if level_of(st) == ERROR and not st.name.startswith("hil_runner"):
                    self.errors.setdefault(st.name, st.message)

        def on_clock(msg):
            self.sim_time = msg.clock.sec + msg.clock.nanosec * 1e-9

        self.node.create_subscription(qos.TOPICS[qos.DIAGNOSTICS].msg_class, qos.DIAGNOSTICS, on_diag,
                                      qos.RELIABLE)
        def on_odom(msg):  # only the first one matters: then stop taking 50 Hz odometry
            if not self.odom_seen:
                self.odom_seen, self.first_odom_wall = True, time.monotonic()
                self.node.destroy_subscription(self._odom_sub)

        self.node.create_subscription(Clock, qos.CLOCK, on_clock, qos.RELIABLE)
        self._odom_sub = self.node.create_subscription(qos.TOPICS[qos.ODOM].msg_class, qos.ODOM, on_odom,
                                                       qos.HIGH_RATE)
        self.pub = self.node.create_publisher(qos.TOPICS[qos.DIAGNOSTICS].msg_class, qos.DIAGNOSTICS, qos.RELIABLE)

    def spin(self, seconds: float) -> None:
        self.executor.spin_once(timeout_sec=seconds)

    def report_death(self, name: str, code: int) -> None:
        stamp = self.node.get_clock().now().to_msg()
        self.pub.publish(self._array(stamp, [self._status("hil_runner: processes", self._error,
                                                          f"process {name} exited with code {code}",
                                                          {"process": name, "exit_code": code})]))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def _stats(path: Path, errors: list) -> dict:
    """A node's stats file ({} if absent); one that cannot be read (e.g. cut off by a full disk)
    is an error of the run, not a crash of the runner."""
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        errors.append(f"{path.name}: unreadable ({exc})")
        return {}


def _latency(data: dict) -> dict:
    lat = np.asarray(data.get("latency_ms", []), dtype=float)
    out = {k: data[k] for k in ("cycles", "safe_stop_cycles", "send_errors") if k in data}
    if lat.size:
        out.update(samples=int(lat.size), median_ms=float(np.median(lat)), p99_ms=float(np.percentile(lat, 99)),
                   max_ms=float(lat.max()))
    return out


def plant_rt_priority(tracker: int, requested: int | None) -> int:
    """SCHED_FIFO priority of the plant's process (0: normal scheduling): `requested`, which must
    lie below the tracker's, or by default PLANT_RT_PRIORITY capped below it; 0 when the tracker
    runs normally (a real-time plant would then preempt the device under test)."""
    if not tracker:
        return 0
    if requested is None:
        return min(PLANT_RT_PRIORITY, tracker - 1)
    if not 0 <= requested < tracker:
        raise ValueError(f"plant_rt_priority: 0 (normal scheduling) or a SCHED_FIFO priority below the "
                         f"tracker's {tracker}, got {requested}")
    return requested


def run_hil(opts: HilOptions, log=print) -> HilResult:
    """Run one HIL scenario (see module doc); returns what happened (never raises on node faults).
    In real time the run holds a CPU wake-up latency request while it lasts (hil/pm_qos.py).
    A two-host run goes in a fresh interpreter (`_run_in_fresh_process`)."""
    if opts.two_hosts and not _FRESH_PROCESS:
        return _run_in_fresh_process(opts, log)
    with pm_qos.low_latency(opts.realtime and opts.low_latency) as request:
        if opts.realtime:
            log(f"awoisv-hil: CPU wake-up latency request: {request}")
        return _run_hil(opts, log, request)


_FRESH_PROCESS = False   # True in the interpreter `_run_in_fresh_process` starts


def _check_two_hosts(mode: str) -> None:
    if mode != "netns":
        raise ValueError("two hosts: needs the private network namespace (--can auto where unshare is "
                         f"permitted, or netns), not isolation {mode}")


def _run_in_fresh_process(opts: HilOptions, log) -> HilResult:
    """Run a two-host run in a new interpreter and return its result. Fast DDS takes the host's
    network interfaces once, at a process's first participant: a monitor in a process that had
    one before the controller's veth end existed announces no address on the link, and the
    vehicle host never reaches it (the plant waited out its start-up, the runner got no /clock).
    SIGINT/SIGTERM are passed on to the run, which stops in order; the run dies with this process."""
    import pickle
    import subprocess
    from multiprocessing.connection import Connection

    _check_two_hosts(resolve_mode(opts.can))   # before any process starts
    read_fd, write_fd = os.pipe()
    package_root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [package_root, os.environ.get("PYTHONPATH")]))}
    code = f"from awoisv_ros.hil.runner import _fresh_process_main; _fresh_process_main({write_fd})"
    child = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, pass_fds=(write_fd,), env=env)
    os.close(write_fd)
    previous = {sig: signal.signal(sig, lambda signum, frame: child.send_signal(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    conn = Connection(read_fd, writable=False)
    try:
        child.stdin.write(pickle.dumps(opts))
        child.stdin.close()
        while True:
            try:
                kind, value = conn.recv()
            except EOFError:
                break
            if kind == "log":
                log(value)
            elif kind == "error":
                raise ValueError(value)
            else:
                return value
    finally:
        conn.close()
        child.wait()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if child.returncode in (-signal.SIGINT, -signal.SIGTERM):
        raise KeyboardInterrupt
    raise RuntimeError(f"two hosts: the run's process exited with code {child.returncode} and no result "
                       f"(its output is above)")


def _fresh_process_main(fd: int) -> None:
    """The fresh interpreter's side of `_run_in_fresh_process`: options on stdin; the result, an
    option error or the log lines go back over pipe `fd`; ends with its parent (SIGTERM: the run
    stops in order)."""
    import pickle
    from multiprocessing.connection import Connection

    from .processes import die_with_parent

    global _FRESH_PROCESS
    die_with_parent()
    _FRESH_PROCESS = True
    opts = pickle.loads(sys.stdin.buffer.read())
    conn = Connection(fd, readable=False)
    try:
        result = run_hil(opts, log=lambda *parts: conn.send(("log", " ".join(map(str, parts)))))
    except ValueError as exc:
        conn.send(("error", str(exc)))
    else:
        conn.send(("result", result))
    finally:
        conn.close()


def _run_hil(opts: HilOptions, log, cpu_latency_request: str) -> HilResult:
    from ..frenet import load_scenario

    mode = resolve_mode(opts.can)
    if opts.two_hosts:
        _check_two_hosts(mode)
    if not 0 <= opts.rt_priority <= 99:
        raise ValueError(f"rt_priority: 0 (normal scheduling) or a SCHED_FIFO priority 1-99, got {opts.rt_priority}")
    plant_priority = plant_rt_priority(opts.rt_priority, opts.plant_rt_priority)
    scenario = load_scenario(opts.scenario, speed=opts.speed)
    if scenario.speed > SPEED_REF_LIMIT_MPS:
        raise ValueError(f"speed: the scenario's peak {scenario.speed:g} m/s exceeds what the CAN link carries "
                         f"(DriveCmd.SpeedRef, +-{SPEED_REF_LIMIT_MPS:g} m/s in msg_bridge/awoisv.dbc)")
    sim_end = opts.duration or scenario.max_time
    timeout = opts.timeout or (sim_end + 60.0 if opts.realtime else 60.0 + 5.0 * sim_end)
    domain = opts.domain_id if opts.domain_id is not None else 1 + os.getpid() % 100
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    run_dir = Path(opts.out).resolve() / f"{Path(opts.scenario).stem}_{opts.controller}_{stamp}_{os.getpid()}"
    over = run_dir / "overrides.yaml"
    try:
        run_dir.mkdir(parents=True)
        over.write_text(yaml.safe_dump(overrides(opts, mode, run_dir), sort_keys=False))
    except OSError as exc:
        raise ConfigError(None, "--out", f"cannot create the run directory {run_dir}: {exc.strerror or exc}") from None
    check_params_files([nodes_file(), mpc_file(), over])   # bad configuration fails before any node starts
    env = isolation.ros_env(domain)
    if opts.two_hosts:
        env = two_hosts.host_env(env)
    # the runner's monitor (on the controller host) takes the nodes' DDS settings
    os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID",
                                           "FASTDDS_BUILTIN_TRANSPORTS") if k in env})
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    from ..nodes.runtime import StopRequest  # rclpy: loaded here, not at import (--help stays fast)

    stop = StopRequest()   # from here on a signal stops the run in order (checked at each turn)
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    procs = ProcessGroup(env, run_dir / "logs", opts.niceness)
    removed_dead = clean_dead_runs()
    if removed_dead:
        log(f"awoisv-hil: removed {len(removed_dead)} shared-memory files left by dead earlier runs")
    shm = ShmTracker(RUN_REGISTRY / f"{os.getpid()}.json", run_dir)
    groups = _groups(mode, opts.compose_tracker)
    log(f"awoisv-hil: {opts.scenario} / {opts.controller}, {'real time' if opts.realtime else 'sim time'}, "
        f"isolation {mode}, ROS_DOMAIN_ID {domain}, run dir {run_dir}")
    tracker_procs = [name for name, nodes in groups if set(nodes) <= set(TRACKER)]
    plant_proc = next(name for name, nodes in groups if "plant_simulator" in nodes)
    summary = run_dir / "hil_summary.json"
    progress = {"status": "running", "pid": os.getpid(), "run_dir": str(run_dir), "mode": mode, "domain_id": domain,
                "sim_time_s": 0.0, "wall_time_s": 0.0, "deaths": [], "errors": []}
    _save_summary(summary, progress, log)
    bar = ScenarioProgress(opts.duration or min(scenario.nominal_duration, sim_end),
                           f"{Path(opts.scenario).stem}/{opts.controller}", opts.progress, limit_s=sim_end)
    monitor = None
    deaths, killed = [], False
    monitor_errors, sim_time, stop_reason = {}, 0.0, ""
    tracker_scheduling = plant_scheduling = "normal"
    t0 = time.monotonic()
    t_fail = t_over = None
    cpu_start = None
    codes, cpu, removed = {}, {}, []
    vehicle_host, link, host_errors = None, {}, []
    try:
        if opts.two_hosts and not stop:
            try:
                vehicle_host = two_hosts.VehicleHost.create()
                log(f"awoisv-hil: two hosts: controller {two_hosts.CONTROLLER_ADDR} ({two_hosts.CONTROLLER_IF}) "
                    f"<-veth-> vehicle {two_hosts.VEHICLE_ADDR} ({two_hosts.VEHICLE_IF}): "
                    f"{', '.join(two_hosts.VEHICLE_NODES)}")
            except OSError as exc:
                stop_reason = f"two hosts: {exc}"
                log(f"awoisv-hil: ERROR {stop_reason}")
        for name, nodes in groups:
            if stop or stop_reason:
                break
            extra = BACKGROUND_NICENESS.get(name, 0) if opts.realtime else 0
            rt = 0
            if opts.realtime:   # a process that mixes the plant with tracker nodes (inprocess) runs normally
                rt = (opts.rt_priority if name in tracker_procs
                      else plant_priority if nodes == ["plant_simulator"] else 0)
            vehicle = vehicle_host is not None and set(nodes) <= set(two_hosts.VEHICLE_NODES)
            procs.start(name, _argv(nodes, [nodes_file(), mpc_file(), over]), extra, rt,
                        netns=vehicle_host.netns if vehicle else None)
            shm.observe(procs.pids())   # registered at once: a runner killed now leaves a record
        if not stop and not stop_reason:
            tracker_scheduling = ", ".join(sorted({scheduling(procs.procs[n].pid) for n in tracker_procs})) or "normal"
            plant_scheduling = scheduling(procs.procs[plant_proc].pid)
            if opts.realtime:
                log(f"awoisv-hil: tracker scheduling: {tracker_scheduling}, plant: {plant_scheduling}"
                    + ("" if tracker_scheduling.startswith("SCHED_FIFO") or not opts.rt_priority else
                       " (SCHED_FIFO needs root or an RLIMIT_RTPRIO)"))
            monitor = _Monitor(domain)
            shm.observe_runner()
        t_progress = time.monotonic()
        while monitor is not None and not stop:
            monitor.spin(0.1)
            shm.observe(procs.pids())
            elapsed = time.monotonic() - t0
            if opts.realtime:  # scenario time runs from the plant's first state on
                sim_time = time.monotonic() - monitor.first_odom_wall if monitor.odom_seen else 0.0
            else:
                sim_time = monitor.sim_time
            bar.update(sim_time)
            if cpu_start is None and monitor.odom_seen:
                cpu_start = procs.cpu_seconds()
                log("awoisv-hil: running (first plant state received)")
            if opts.kill and not killed and sim_time >= opts.kill[1]:
                target = next(name for name, nodes in groups if opts.kill[0] in nodes)
                log(f"awoisv-hil: killing {target} at t = {sim_time:.2f} s (requested)")
                procs.procs[target].popen.kill()
                killed = True
            for name, code in procs.exited().items():
                if name not in [d["process"] for d in deaths]:
                    deaths.append({"process": name, "exit_code": code, "t": round(sim_time, 3)})
                    monitor.report_death(name, code)
                    log(f"awoisv-hil: ERROR process {name} exited with code {code}; the others keep "
                        f"their safe state")
                    t_fail = t_fail or time.monotonic()
            if time.monotonic() - t_progress >= 1.0:
                t_progress = time.monotonic()
                progress.update(sim_time_s=round(sim_time, 3), wall_time_s=round(elapsed, 3), deaths=deaths,
                                errors=[f"{k}: {v}" for k, v in sorted(monitor.errors.items())])
                _save_summary(summary, progress, log)
            if monitor.finished:
                break
            if plant_proc in [d["process"] for d in deaths]:
                stop_reason = f"the plant's process {plant_proc} died"
                break
            if t_fail is not None and time.monotonic() - t_fail > opts.failure_grace:
                stop_reason = "a process died"
                break
            if opts.duration and sim_time >= opts.duration + 1.0:
                # past the duration: give path_preprocessor's 'finished' status the same wall-clock
                # grace as a failure (at several times real time 1 s of scenario is a few 100 ms)
                t_over = t_over or time.monotonic()
                if time.monotonic() - t_over > opts.failure_grace:
                    stop_reason = f"--duration {opts.duration} s passed without path_preprocessor's 'finished'"
                    break
            if elapsed > timeout:
                stop_reason = f"wall timeout {timeout:.0f} s"
                log(f"awoisv-hil: {stop_reason}")
                break
        if monitor is not None and not stop:
            for _ in range(3):
                monitor.spin(0.05)
        if stop:
            stop_reason = f"interrupted by {signal.Signals(stop.signum).name}"
            log(f"awoisv-hil: {stop_reason}, stopping the nodes")
        if monitor is not None:
            monitor_errors = dict(monitor.errors)   # what the nodes reported while the run was on
    finally:
        finished = monitor is not None and monitor.finished
        bar.finish("finished" if finished else "stopped before the end", complete=finished)
        stop_order = [plant_proc] + [n for n, _ in groups if n not in (plant_proc, "recorder")] + ["recorder"]
        shm.observe(procs.pids())
        cpu_end = procs.cpu_seconds()
        cpu = {n: round(cpu_end[n] - (cpu_start or {}).get(n, 0.0), 3) for n in cpu_end}
        codes = procs.stop(stop_order)
        if monitor is not None:
            sim_time = monitor.sim_time if not opts.realtime else sim_time
            shm.observe([os.getpid()])
            monitor.close()
        removed = shm.cleanup()
        shm.forget()
        if vehicle_host is not None:
            try:
                link = vehicle_host.link_counters()
            except (OSError, ValueError, KeyError) as exc:
                link = {"error": str(exc)}
            try:
                vehicle_host.close()
            except OSError as exc:
                host_errors.append(f"two hosts: {exc} (one-host CAN in this namespace needs it)")
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    wall = time.monotonic() - t0
    for d in deaths:
        codes.pop(d["process"], None)
    finished = monitor is not None and monitor.finished
    failure = stop_reason
    if finished:
        failure = finish_failure(monitor.finish_values, scenario.stop_s, min(sim_end, scenario.max_time), sim_time)
        finished = not failure
    elif not failure:
        failure = "the run stopped before the scenario's end"
    stats_errors: list = []
    plant = _stats(run_dir / "plant_stats.json", stats_errors)
    latency = _latency(_stats(run_dir / "can_bridge_stats.json", stats_errors))
    result = HilResult(str(run_dir), str(run_dir / "bag"), mode, domain, finished, wall,
                       plant.get("sim_time_s", sim_time), codes, deaths,
                       [f"{k}: {v}" for k, v in sorted(monitor_errors.items())]
                       + (["interrupted"] if stop else []) + host_errors + stats_errors,
                       removed, sorted(shm.candidates()), plant, cpu, latency, None, cpu_latency_request,
                       tracker_scheduling, plant_scheduling, "" if finished else failure, removed_dead,
                       hosts=2 if opts.two_hosts else 1, link=link)
    bag = run_dir / "bag"
    if bag.is_dir() and not (bag / "metadata.yaml").is_file():
        result.bag_complete = False
        result.errors.append(f"bag: unfinished (no metadata.yaml; recorder killed or disk full): the report "
                             f"reads its intact part, `awoisv-bag-reindex {bag}` rebuilds it")
    if opts.report and bag.is_dir():
        from ..bag.report import report

        try:
            result.metrics = report(bag, run_dir / "report")
        except (ValueError, OSError) as exc:
            result.errors.append(f"report: {exc}")
    if deaths and not result.failure:
        result.failure = "a process died: " + ", ".join(d["process"] for d in deaths)
    elif not result.bag_complete and not result.failure:
        result.failure = "the bag is unfinished"
    elif not result.ok and not result.failure:
        result.failure = "a process exited with an error: " + ", ".join(
            f"{n} ({c})" for n, c in sorted(codes.items()) if c != 0)
    _save_summary(summary, {"status": result.status, **asdict(result)}, log, final=True)
    return result


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(prog="awoisv-hil", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="case3", help="scenario name or YAML file (default case3: "
                    f"{describe('config/scenarios/case3.yaml')}); node parameters from {describe('config/nodes.yaml')}")
    ap.add_argument("--controller", default="ft-ltvmpc", help="ltvmpc | t-ltvmpc | ft-ltvmpc | nmpc | cmpc")
    ap.add_argument("--speed", type=float, help="peak speed override, m/s")
    ap.add_argument("--duration", type=float, help="stop after this much scenario time, s")
    ap.add_argument("--realtime", action="store_true", help="real-time 50 Hz instead of lock-step sim time")
    ap.add_argument("--out", default="results/hil", help="parent of the run directory")
    ap.add_argument("--can", default="auto", choices=MODES,
                    help="auto: private network namespace if possible (udp_multicast CAN between processes), "
                         "else can_bridge+plant in one process on the virtual bus; socketcan: --can-channel")
    ap.add_argument("--can-channel", default="vcan0", help="socketcan device for --can socketcan")
    ap.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default 1 + pid %% 100)")
    ap.add_argument("--compose-tracker", action="store_true",
                    help="run path_preprocessor, mpc_solver, wheel_angles, can_bridge in one process")
    ap.add_argument("--no-low-latency", action="store_true",
                    help="real time: do not request low CPU wake-up latency (/dev/cpu_dma_latency)")
    ap.add_argument("--rt-priority", type=int, default=TRACKER_RT_PRIORITY,
                    help=f"real time: SCHED_FIFO priority 1-99 of the tracker processes, 0 = normal scheduling "
                         f"(default {TRACKER_RT_PRIORITY}; needs root or an RLIMIT_RTPRIO)")
    ap.add_argument("--plant-rt-priority", type=int,
                    help=f"real time, tracker under SCHED_FIFO: the plant's SCHED_FIFO priority, below the "
                         f"tracker's; 0 = normal scheduling (default {PLANT_RT_PRIORITY}, or one below a lower "
                         f"tracker priority)")
    ap.add_argument("--two-hosts", action="store_true",
                    help="controller side (tracker nodes, runner) and vehicle side (plant_simulator, recorder) "
                         "in two network namespaces joined by a veth pair: DDS discovery on that subnet only, CAN as "
                         "udp_multicast over the link (docs/ros.md 'Two hosts')")
    ap.add_argument("--timeout", type=float, help="wall-clock limit, s")
    ap.add_argument("--no-report", action="store_true",
                    help="skip the report (metrics.json and figures from the bag) after the run")
    ap.add_argument("--no-progress", action="store_true",
                    help="no progress bar (scenario time and real-time factor on stderr, shown only on a terminal)")
    args = ap.parse_args(argv)
    if args.can == "auto" and not isolation.in_private_netns() and isolation.unshare_flags() is not None:
        isolation.reexec_in_netns([sys.executable, "-m", "awoisv_ros.hil.runner", *argv])
    opts = HilOptions(scenario=args.scenario, controller=args.controller, speed=args.speed, duration=args.duration,
                      realtime=args.realtime, out=args.out, can=args.can, can_channel=args.can_channel,
                      domain_id=args.domain_id, report=not args.no_report, compose_tracker=args.compose_tracker,
                      timeout=args.timeout, low_latency=not args.no_low_latency, rt_priority=args.rt_priority,
                      plant_rt_priority=args.plant_rt_priority, progress=False if args.no_progress else None,
                      two_hosts=args.two_hosts)
    try:
        result = run_hil(opts)
    except ValueError as exc:
        print(f"awoisv-hil: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:   # SIGINT before the run's own handler was in place: nothing started yet
        print("awoisv-hil: interrupted before the run started", file=sys.stderr)
        return 130
    print(f"awoisv-hil: {'finished' if result.finished else 'NOT finished'} after {result.wall_time_s:.1f} s wall, "
          f"{result.sim_time_s:.1f} s scenario time; plant: missed periods {result.plant.get('missed_periods')}, "
          f"real-time factor {result.plant.get('real_time_factor', math.nan):.2f}")
    if result.latency.get("samples"):
        lat = result.latency
        print(f"awoisv-hil: odometry -> CAN latency median {lat['median_ms']:.2f} ms, p99 {lat['p99_ms']:.2f} ms, "
              f"max {lat['max_ms']:.2f} ms")
    for d in result.deaths:
        print(f"awoisv-hil: process {d['process']} died (exit code {d['exit_code']}) at t = {d['t']} s")
    for e in result.errors:
        print(f"awoisv-hil: error diagnostic: {e}")
    if result.metrics:
        m = result.metrics
        print(f"awoisv-hil: lateral error median {m['lateral_error_median_m']:.3f} m (max "
              f"{m['lateral_error_max_m']:.3f}), heading error median {m['heading_error_median_deg']:.2f} deg (max "
              f"{m['heading_error_max_deg']:.2f}), solve time median {m['solve_time_median_ms']:.2f} ms; "
              f"report in {Path(result.run_dir) / 'report'}")
    print(f"awoisv-hil: removed {len(result.removed_shm)} leftover shared-memory files; bag {result.bag}")
    if not result.ok:
        print(f"awoisv-hil: FAILED: {result.failure or 'a process exited with an error'} "
              f"(summary {Path(result.run_dir) / 'hil_summary.json'})", file=sys.stderr)
    return 0 if result.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
