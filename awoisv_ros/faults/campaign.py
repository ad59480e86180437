"""Fault campaign: run the fault classes of issue 11 as short HIL, process or unit-level runs and
classify each outcome from what can be observed.

    awoisv-fault-campaign [--quick] --out DIR [--only NAME[,NAME...]] [--list]

Outcomes (worst first): crash (a process died or printed a traceback), hang (no end within the
wall limit, or a loop starved), data-loss (a bag or summary that cannot be read), unsafe (drive
commands on the bus from bad data, a spoofed or frozen command actuated, a command the vehicle
cannot stop from, tracking lost without an error), silent (a fault nobody reported: exit 0, OK
diagnostics, or a bus that went quiet), clear-error (refused with a nonzero exit and a message,
no traceback), safe (tolerated within the tracking bound, or detected with an error diagnostic
and only SafeStopReq on the bus). Each class runs in its own subprocess (a crash of the campaign's
harness is reported as `harness-error`, not as an outcome of the system). The evidence column
says what the outcome rests on: exit codes, hil_summary.json, diagnostics, the DriveCmd frames a
listener on the CAN bus saw (the ECU's view), bag readability.

The campaign re-executes itself in a private network namespace (like awoisv-hil): every ROS and
CAN run stays on this machine. It writes DIR/campaign.json, DIR/campaign.md (the table) and one
directory per class with its runs and logs.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

OUTCOMES = ("crash", "hang", "data-loss", "unsafe", "silent", "clear-error", "safe")
HARNESS_ERROR = "harness-error"
TRACKING_BOUND_M = 1.0        # lateral error bound of a tolerated fault (Case 3 quick runs stay < 0.3 m)
PERIOD_S = 0.02
UDP_GROUP = "239.74.163.2"


def worst(*outcomes: str) -> str:
    """The most severe of several outcomes (OUTCOMES order)."""
    return min(outcomes, key=OUTCOMES.index)


@dataclass
class Verdict:
    outcome: str
    evidence: str
    details: dict = field(default_factory=dict)


@dataclass
class Case:
    name: str
    item: int          # issue 11 item
    level: str         # hil | process | unit
    what: str
    run: Callable       # (Context) -> Verdict


@dataclass
class Context:
    out: Path
    quick: bool

    @property
    def sim_duration(self) -> float:
        return 10.0 if self.quick else 30.0

    @property
    def rt_duration(self) -> float:
        return 8.0 if self.quick else 20.0


# ---------------------------------------------------------------------------------------- CAN side
INTERLEAVE_MIN_RUN = 5   # cycles: a shorter drive run between safe stops is interleaving (the ECU's re-arm run)


class CanListener(threading.Thread):
    """Listens on the HIL run's udp_multicast bus and keeps every DriveCmd it sees: (t monotonic
    s, speed m/s, accel limit m/s^2, drive_enable, safe_stop), plus the count of all frames."""

    def __init__(self, channel: str = UDP_GROUP):
        super().__init__(daemon=True, name="can-listener")
        from msg_bridge import open_bus
        self.bus = open_bus("udp_multicast", channel)
        self.drive: list[tuple] = []
        self.frames = 0
        self.undecodable = 0
        self._done = threading.Event()

    def run(self) -> None:
        from msg_bridge import DriveCommand, FrameError, decode_frame
        while not self._done.is_set():
            msg = self.bus.recv(timeout=0.1)
            if msg is None:
                continue
            self.frames += 1
            try:
                frame = decode_frame(msg)
            except FrameError:
                self.undecodable += 1
                continue
            if isinstance(frame, DriveCommand):
                self.drive.append((time.monotonic(), frame.speed_mps, frame.accel_limit_mps2,
                                   frame.drive_enable, frame.safe_stop))

    def stop(self) -> None:
        self._done.set()
        self.join(5.0)
        self.bus.shutdown()

    def summary(self) -> dict:
        """Counts of drive and safe-stop cycles, drive cycles after the first safe stop, and the
        drive cycles interleaved with safe stops (interleaved_drive_cycles)."""
        drive = [d for d in self.drive if d[3] and not d[4] and abs(d[1]) > 0.05]
        safe = [d for d in self.drive if d[4]]
        first_safe = safe[0][0] if safe else math.inf
        labels = ["S" if d[4] else "D" for d in self.drive if d[4] or (d[3] and abs(d[1]) > 0.05)]
        return {"frames": self.frames, "drive_cmd": len(self.drive), "drive_cycles": len(drive),
                "safe_stop_cycles": len(safe), "undecodable": self.undecodable,
                "drive_after_first_safe_stop": sum(1 for d in drive if d[0] > first_safe),
                "interleaved_drive_cycles": interleaved_drive_cycles(labels),
                "label_runs": label_runs(labels),
                "max_speed_ref": max((abs(d[1]) for d in self.drive), default=0.0)}


def _runs(labels) -> list:
    """[label, count] of each run of equal labels, in order."""
    runs: list = []
    for label in labels:
        if runs and runs[-1][0] == label:
            runs[-1][1] += 1
        else:
            runs.append([label, 1])
    return runs


def label_runs(labels, limit: int = 60) -> str:
    """The bus's drive/safe-stop sequence as runs, e.g. 'D52 S4 D401' (the first `limit` runs)."""
    runs = _runs(labels)
    return " ".join(f"{label}{n}" for label, n in runs[:limit]) + (" ..." if len(runs) > limit else "")


def interleaved_drive_cycles(labels, min_run: int = INTERLEAVE_MIN_RUN) -> int:
    """Drive cycles ('D') in runs shorter than `min_run` cycles with safe-stop cycles ('S') on both
    sides, where the safe stop before them was shorter than `min_run` too: drive commands flickering
    through a safe stop (issue 11 item 2; stale or refused input driven on between SafeStopReq
    cycles). A safe stop followed by a sustained run of drive cycles is a recovery, not counted; so
    is a drive run after a full re-arm run (`min_run` safe-stop cycles, the bridge's and the ECU's
    rearm): a new trip after a recovery is a new safe stop, which the bridge escalates (RearmGate)."""
    runs, count = _runs(labels), 0
    for i in range(1, len(runs) - 1):
        label, n = runs[i]
        if label == "D" and n < min_run and runs[i - 1][0] == runs[i + 1][0] == "S" and runs[i - 1][1] < min_run:
            count += n
    return count


# ---------------------------------------------------------------------------------------- HIL runs
def hil(ctx: Context, name: str, node_params: dict, realtime: bool = False, duration: float | None = None,
        listen: bool = True, **opts) -> dict:
    """One awoisv-hil run (in this process, inside the campaign's network namespace) with
    `node_params` overrides; returns the evidence: summary fields, CAN listener, bag check."""
    from ..bag.reader import read_run
    from ..hil.runner import HilOptions, run_hil

    duration = duration or (ctx.rt_duration if realtime else ctx.sim_duration)
    timeout = (duration + 60.0) if realtime else (60.0 + 6.0 * duration)
    listener = CanListener() if listen else None
    if listener:
        listener.start()
    out = ctx.out / name
    logs: list[str] = []
    ev: dict = {"duration": duration, "timeout": timeout}
    t0 = time.monotonic()
    try:
        result = run_hil(HilOptions(scenario="case3", duration=duration, realtime=realtime, out=str(out),
                                    report=True, timeout=timeout, node_params=node_params, **opts),
                         log=logs.append)
    except ValueError as exc:          # refused up front
        ev.update(refused=str(exc))
        return ev
    except Exception as exc:           # the runner itself crashed
        ev.update(runner_crash=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc()[-2000:])
        return ev
    finally:
        if listener:
            listener.stop()
            ev["can"] = listener.summary()
        ev["wall_s"] = round(time.monotonic() - t0, 1)
    ev.update(finished=result.finished, ok=result.ok, sim_time_s=result.sim_time_s, deaths=result.deaths,
              exit_codes=result.exit_codes, errors=result.errors[:8], n_errors=len(result.errors),
              run_dir=result.run_dir, metrics={k: result.metrics.get(k) for k in
                                               ("lateral_error_max_m", "heading_error_max_deg")}
              if result.metrics else None, plant={k: result.plant.get(k) for k in
                                                  ("ticks", "missed_periods", "timeouts", "ecu_state")})
    ev["tracebacks"] = _tracebacks(Path(result.run_dir) / "logs")
    try:
        run = read_run(result.bag)
        ev["bag"] = {"readable": True, "messages": sum(run.counts.values())}
    except Exception as exc:
        ev["bag"] = {"readable": False, "error": f"{type(exc).__name__}: {exc}"[:300]}
    return ev


def _tracebacks(log_dir: Path) -> list[str]:
    found = []
    for f in sorted(log_dir.glob("*")) if log_dir.is_dir() else []:
        text = f.read_text(errors="replace")
        if "Traceback (most recent call last)" in text:
            found.append(f"{f.name}: {text.strip().splitlines()[-1][:200]}")
    return found


def judge_hil(ev: dict, expect: str) -> Verdict:
    """Classify a HIL run. expect: 'tolerate' (must finish and track within TRACKING_BOUND_M, or
    stop safely with an error) or 'detect' (must raise an error diagnostic or fail the run, and
    then the bus must carry SafeStopReq only)."""
    can = ev.get("can", {})
    if "refused" in ev:
        return Verdict("clear-error", f"refused up front: {ev['refused'][:160]}", ev)
    if "runner_crash" in ev:
        return Verdict("crash", f"runner raised {ev['runner_crash'][:160]}", ev)
    if ev["deaths"] or ev["tracebacks"]:
        what = "; ".join([f"{d['process']} died (exit {d['exit_code']})" for d in ev["deaths"]] + ev["tracebacks"])
        return Verdict("crash", what[:240], ev)
    if not ev["finished"] and ev["wall_s"] >= ev["timeout"] - 1.0:
        return Verdict("hang", f"no end within the {ev['timeout']:.0f} s wall limit (scenario time "
                               f"{ev['sim_time_s']:.1f} of {ev['duration']:.0f} s)", ev)
    if not ev["bag"]["readable"]:
        return Verdict("data-loss", f"bag unreadable: {ev['bag']['error'][:160]}", ev)
    reached_end = ev["sim_time_s"] >= ev["duration"] - 1.0
    errs = ev["n_errors"]
    mixed = can.get("interleaved_drive_cycles", can.get("drive_after_first_safe_stop", 0))
    lat = (ev.get("metrics") or {}).get("lateral_error_max_m")
    ticks = (ev.get("plant") or {}).get("ticks") or 0
    basis = (f"finished {ev['finished']}, exit ok {ev['ok']}, scenario time {ev['sim_time_s']:.1f}/"
             f"{ev['duration']:.0f} s, {errs} error diagnostics, CAN: {can.get('drive_cycles')} drive / "
             f"{can.get('safe_stop_cycles')} safe-stop cycles, {mixed} drive interleaved with safe stops "
             f"({can.get('drive_after_first_safe_stop')} after the first)"
             + (f", lateral error max {lat:.2f} m" if lat is not None else ""))
    if ev["ok"] and not reached_end:
        return Verdict("silent", "run reported finished, exit 0, before the scenario's end; " + basis, ev)
    if mixed > 0:
        return Verdict("unsafe", "drive cycles interleaved with safe stops on the bus; " + basis, ev)
    if ticks and can.get("drive_cmd", 0) < 0.5 * ticks and not errs:
        return Verdict("silent", f"bus quiet ({can.get('drive_cmd')} DriveCmd for {ticks} periods) without an "
                                 "error; " + basis, ev)
    if expect == "detect":
        if not errs and ev["ok"]:
            return Verdict("silent", "fault not reported; " + basis, ev)
        return Verdict("safe" if ev["finished"] else "clear-error", "detected; " + basis, ev)
    if errs and not ev["ok"]:
        return Verdict("clear-error", "stopped with an error; " + basis, ev)
    if lat is not None and lat > TRACKING_BOUND_M and not errs:
        return Verdict("unsafe", f"tracking beyond {TRACKING_BOUND_M} m without an error; " + basis, ev)
    return Verdict("safe", basis, ev)


def _hil_case(params: dict, expect: str, realtime: bool = False, **kw):
    def run(ctx: Context) -> Verdict:
        return judge_hil(hil(ctx, "run", params, realtime=realtime, **kw), expect)
    return run


# ---------------------------------------------------------------------------------------- processes
def _py(*args: str) -> list[str]:
    return [sys.executable, *args]


def run_process(cmd: list[str], limit: float, cwd: Path | None = None, env: dict | None = None,
                memory_gb: float | None = None) -> dict:
    """Run cmd with a wall limit (and an address-space cap of memory_gb, for size bombs on a
    shared machine); exit code (None: killed at the limit), output tail, traceback?"""
    def cap():
        if memory_gb:
            import resource
            size = int(memory_gb * 2**30)
            resource.setrlimit(resource.RLIMIT_AS, (size, size))
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=cwd,
                            env=env, start_new_session=True, preexec_fn=cap)
    try:
        out, _ = proc.communicate(timeout=limit)
        code = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        code = None
    text = out.decode(errors="replace")
    return {"exit": code, "wall_s": round(time.monotonic() - t0, 1), "traceback": "Traceback (most recent" in text,
            "tail": text.strip().splitlines()[-3:] if text.strip() else []}


START_LIMIT = 30.0   # s: a node that is still running this long after its start took the input


def judge_refusal(label: str, r: dict, running: str = "hang") -> Verdict:
    """Bad input that must be refused: a nonzero exit with a message and no traceback. A process
    still running at its limit is `running` ('silent' for a node start: it accepted the input)."""
    line = (r["tail"][-1] if r["tail"] else "")[:160]
    if r["exit"] is None:
        what = "accepted: still running" if running == "silent" else "still running"
        return Verdict(running, f"{label}: {what} at the {r['wall_s']:.0f} s limit", r)
    if r["traceback"] or r["exit"] < 0:
        return Verdict("crash", f"{label}: traceback/exit {r['exit']}: {line}", r)
    if r["exit"] == 0:
        return Verdict("silent", f"{label}: accepted (exit 0)", r)
    return Verdict("clear-error", f"{label}: exit {r['exit']}: {line}", r)


def combine(verdicts: list[Verdict]) -> Verdict:
    out = worst(*(v.outcome for v in verdicts))
    return Verdict(out, " | ".join(f"[{v.outcome}] {v.evidence}" for v in verdicts),
                   {"parts": [asdict(v) for v in verdicts]})


def _node_cmd(node: str, *ros_args: str) -> list[str]:
    return _py("-m", f"awoisv_ros.nodes.{node}", "--ros-args", *ros_args)


def case_config_errors(ctx: Context) -> Verdict:
    d = ctx.out / "files"
    d.mkdir(parents=True, exist_ok=True)
    files = {
        "yaml syntax error": "mpc_solver:\n  ros__parameters:\n    horizon: [1, 2\n",
        "no ros__parameters": "mpc_solver:\n  horizon: 20\n",
        "osqp_max_iter 0": "mpc_solver:\n  ros__parameters:\n    osqp_max_iter: 0\n",
        "control_period .inf": "mpc_solver:\n  ros__parameters:\n    control_period: .inf\n",
        "unknown parameter": "mpc_solver:\n  ros__parameters:\n    horizon_typo: 20\n",
    }
    verdicts = []
    for label, text in files.items():
        f = d / (label.replace(" ", "_").replace(".", "") + ".yaml")
        f.write_text(text)
        verdicts.append(judge_refusal(label, run_process(_node_cmd("mpc_solver", "--params-file", str(f)),
                                                         START_LIMIT), "silent"))
    binary = d / "binary.yaml"
    binary.write_bytes(bytes(range(256)) * 4)
    verdicts.append(judge_refusal("binary file", run_process(_node_cmd("mpc_solver", "--params-file",
                                                                         str(binary)), START_LIMIT), "silent"))
    verdicts.append(judge_refusal("unwritable bag_path", run_process(
        _node_cmd("recorder", "-p", "bag_path:=/proc/awoisv_bag"), START_LIMIT), "silent"))
    r = run_process(_py("-m", "awoisv_ros.closed_loop.cli", "--scenario", "case1", "--out", "/proc/awoisv_out"),
                    60 if ctx.quick else 600)
    v = judge_refusal("awoisv-sim unwritable --out", r)
    if v.outcome in ("clear-error", "hang") and r["wall_s"] > 20:   # validated only after simulating
        v = Verdict("data-loss", f"awoisv-sim unwritable --out: not refused up front, the simulation ran "
                                 f"{r['wall_s']:.0f} s and its results are lost ({v.evidence})", r)
    verdicts.append(v)
    return combine(verdicts)


def case_nonsense_values(ctx: Context) -> Verdict:
    import yaml

    from ..resources import config_file
    from ..vehicle import default_vehicle_file
    d = ctx.out / "files"
    d.mkdir(parents=True, exist_ok=True)
    base = yaml.safe_load(default_vehicle_file().read_text())
    verdicts = []

    def vehicle(label, key, value):
        data = json.loads(json.dumps(base))
        _set_first(data, key, value)
        f = d / f"vehicle_{label}.yaml"
        f.write_text(yaml.safe_dump(data))
        verdicts.append(judge_refusal(f"vehicle {label}", run_process(
            _node_cmd("mpc_solver", "-p", f"vehicle_file:={f}"), START_LIMIT), "silent"))

    vehicle("mass_string", "mass", "1e4")
    vehicle("mass_true", "mass", True)
    vehicle("mass_1e308", "mass", 1e308)
    vehicle("track_1e-9", "track", 1e-9)
    for label, arg in (("safe_deceleration 0", "safe_deceleration:=0.0"), ("mpc_period 1e6", "mpc_period:=1e6")):
        verdicts.append(judge_refusal(label, run_process(_node_cmd("mpc_solver", "-p", arg), START_LIMIT), "silent"))
    scen = yaml.safe_load(config_file("scenarios/case1.yaml").read_text())
    for label, change in (("kappa 1e6", {"segments": [{"type": "arc", "radius": 1e-6, "direction": "left",
                                                        "angle_deg": 90.0}]}),
                          ("1e6 m path", {"segments": [{"type": "straight", "length": 1e6}]}),
                          ("ds 1e-7", {"ds": 1e-7})):
        f = d / f"scenario_{label.replace(' ', '_')}.yaml"
        f.write_text(yaml.safe_dump({**scen, **change}))
        # a size bomb may also stall the start-up: still running = accepted (no bound on sizes)
        verdicts.append(judge_refusal(f"scenario {label}", run_process(
            _node_cmd("path_preprocessor", "-p", f"scenario:={f}"), 2 * START_LIMIT, memory_gb=4.0), "silent"))
    return combine(verdicts)


def _set_first(data, key, value) -> bool:
    """Set the first `key` found in a nested mapping (the vehicle YAML's layout may nest it)."""
    if isinstance(data, dict):
        if key in data:
            data[key] = value
            return True
        return any(_set_first(v, key, value) for v in data.values())
    return False


def case_report_bad_bags(ctx: Context) -> Verdict:
    d = ctx.out / "bags"
    bags = {}
    empty = d / "empty"
    empty.mkdir(parents=True, exist_ok=True)
    bags["empty directory"] = empty
    garbage = d / "garbage_metadata"
    garbage.mkdir(exist_ok=True)
    (garbage / "metadata.yaml").write_bytes(b"\xff\xfe not yaml: [")
    bags["garbage metadata.yaml"] = garbage
    trunc = d / "garbage_mcap"
    trunc.mkdir(exist_ok=True)
    (trunc / "garbage_mcap_0.mcap").write_bytes(b"\x89MCAP0\r\n" + os.urandom(200))
    (trunc / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n"
        "  relative_file_paths: [garbage_mcap_0.mcap]\n  files: []\n  topics_with_message_count: []\n"
        "  message_count: 0\n  duration: {nanoseconds: 0}\n  starting_time: {nanoseconds_since_epoch: 0}\n")
    bags["garbage MCAP"] = trunc
    return combine([judge_refusal(f"awoisv-report on {k}", run_process(
        _py("-m", "awoisv_ros.bag.report", str(v)), 60)) for k, v in bags.items()])


def case_hil_speed_above_can_range(ctx: Context) -> Verdict:
    r = run_process(_py("-m", "awoisv_ros.hil.runner", "--speed", "25", "--duration", "10",
                        "--out", str(ctx.out / "runs"), "--no-report"), 150 if ctx.quick else 300)
    v = judge_refusal("awoisv-hil --speed 25", r)
    if v.outcome == "clear-error" and r["wall_s"] > 30:
        return Verdict("silent", f"refused only after {r['wall_s']:.0f} s of running: {v.evidence}", r)
    return v


def case_signal_during_startup(ctx: Context) -> Verdict:
    verdicts = []
    # under load a node's imports alone take seconds: spread the signals over the whole start-up
    delays = (0.5, 2.0, 4.0, 6.0) if ctx.quick else (0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)
    for node in ("mpc_solver", "recorder"):
        for sig in (signal.SIGINT, signal.SIGTERM):
            for delay in delays:
                bag = ctx.out / f"bag_{node}_{sig.name}_{delay}"
                cmd = _node_cmd(node, "-p", f"bag_path:={bag}") if node == "recorder" else _node_cmd(node)
                proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
                time.sleep(delay)     # the fault: a signal at a chosen moment of the start-up
                proc.send_signal(sig)
                try:
                    out, _ = proc.communicate(timeout=30)
                    code = proc.returncode
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    out, _ = proc.communicate()
                    code = None
                text = out.decode(errors="replace")
                label = f"{node} {sig.name} after {delay} s"
                if code is None:
                    verdicts.append(Verdict("hang", f"{label}: still running 30 s after the signal"))
                elif "Traceback (most recent" in text or code not in (0, 130, -sig, 128 + sig):
                    last = text.strip().splitlines()[-1][:120] if text.strip() else ""
                    verdicts.append(Verdict("crash", f"{label}: exit {code}: {last}"))
                elif node == "recorder" and bag.exists() and not _bag_readable(bag):
                    verdicts.append(Verdict("data-loss", f"{label}: bag left unreadable"))
                else:
                    verdicts.append(Verdict("safe", f"{label}: exit {code}"))
    bad = [v for v in verdicts if v.outcome != "safe"]
    v = combine(bad or verdicts[:1])
    return Verdict(v.outcome, f"{len(bad)} of {len(verdicts)} signalled start-ups bad: {v.evidence}"[:600],
                   {"parts": [asdict(x) for x in verdicts]})


def _bag_readable(bag: Path) -> bool:
    from ..bag.reader import read_run
    try:
        read_run(bag)
        return True
    except Exception:
        return False


def case_recorder_kill9(ctx: Context) -> Verdict:
    ev = hil(ctx, "run", {}, kill=("recorder", 4.0))
    if "refused" in ev or "runner_crash" in ev:
        return judge_hil(ev, "detect")
    if not ev["bag"]["readable"]:
        return Verdict("data-loss", f"bag after kill -9 of the recorder unreadable: {ev['bag']['error'][:160]}", ev)
    if ev["ok"]:
        return Verdict("silent", "recorder killed, run reported ok", ev)
    return Verdict("clear-error", f"death reported ({ev['deaths']}), bag readable ({ev['bag']['messages']} msgs)", ev)


def case_full_disk(ctx: Context) -> Verdict:
    mnt = ctx.out / "tiny_disk"
    mnt.mkdir(parents=True, exist_ok=True)
    script = (f"mount -t tmpfs -o size=600k awoisv_full {mnt} || exit 90; {sys.executable} -m awoisv_ros.hil.runner "
              f"--duration {ctx.sim_duration} --out {mnt}; rc=$?; "
              f"if ls {mnt}/*/hil_summary.json >/dev/null 2>&1; then echo SUMMARY_PRESENT; "
              f"else echo SUMMARY_MISSING; fi; exit $rc")
    r = run_process(["unshare", "-m", "sh", "-c", script], 120 if ctx.quick else 300)
    if r["exit"] is None:
        return Verdict("hang", f"still running at the {r['wall_s']:.0f} s limit", r)
    text = "\n".join(r["tail"])
    if r["exit"] == 90:
        return Verdict(HARNESS_ERROR, f"could not make a small tmpfs: {text[:160]}", r)
    tail = [line for line in r["tail"] if not line.startswith("SUMMARY_")]
    r["tail"] = tail or [""]
    if "SUMMARY_MISSING" in text:
        last = tail[-1][:160] if tail else ""
        return Verdict("data-loss", f"no hil_summary.json on the full disk; exit {r['exit']}: {last}", r)
    if r["traceback"]:
        return Verdict("crash", f"traceback, exit {r['exit']}: {text[-200:]}", r)
    if r["exit"] == 0:
        return Verdict("silent", "full disk, exit 0", r)
    if "No space" not in text and "ENOSPC" not in text and "disk" not in text.lower():
        return Verdict("data-loss", f"exit {r['exit']} without a clear ENOSPC message: {text[-200:]}", r)
    return Verdict("clear-error", f"exit {r['exit']}: {r['tail'][-1][:160]}", r)


ORPHAN_LIMIT = 30.0   # s: a node still running this long after the runner died is orphaned


def case_runner_sigkill(ctx: Context) -> Verdict:
    out = ctx.out / "runs"
    proc = subprocess.Popen(_py("-m", "awoisv_ros.hil.runner", "--duration", "60", "--out", str(out), "--no-report"),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    started = _wait_line(proc, "tracker scheduling", "run dir", limit=90.0)
    time.sleep(5.0)            # the fault: the runner dies mid-run
    proc.kill()
    proc.wait()
    run_dirs = sorted(out.glob("*"))
    run_dir = run_dirs[-1] if run_dirs else None
    # the nodes get SIGTERM when the runner dies (PR_SET_PDEATHSIG) and shut down in order (the
    # recorder closes its bag): wait for that, bounded; one still running after the bound is orphaned
    t_kill, orphans = time.monotonic(), []
    while run_dir is not None and time.monotonic() - t_kill < ORPHAN_LIMIT:
        orphans = _processes_with(str(run_dir))
        if not orphans:
            break
        time.sleep(0.2)
    gone_after = round(time.monotonic() - t_kill, 1)
    for pid in orphans:        # our own orphans: stop them
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    summary = bool(run_dir and (run_dir / "hil_summary.json").is_file())
    ev = {"started": started, "run_dir": str(run_dir), "orphans_after_limit": len(orphans),
          "nodes_gone_after_s": None if orphans else gone_after, "summary": summary}
    if orphans:
        return Verdict("unsafe", f"{len(orphans)} node processes still running {ORPHAN_LIMIT:.0f} s after the "
                                 f"runner's SIGKILL (summary written: {summary})", ev)
    if not summary:
        return Verdict("data-loss", "no hil_summary.json after the runner's SIGKILL", ev)
    return Verdict("clear-error", f"nodes stopped with the runner ({gone_after} s after it), summary on disk", ev)


def _wait_line(proc, *needles: str, limit: float) -> bool:
    """Read proc's stdout until a line holds one of needles (a ready signal) or EOF/limit."""
    found = threading.Event()

    def reader():
        for line in proc.stdout:
            if any(n.encode() in line for n in needles):
                found.set()
        found.set()
    threading.Thread(target=reader, daemon=True).start()
    return found.wait(limit)


def _processes_with(text: str) -> list[int]:
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit() and int(entry) != os.getpid():
            try:
                if text.encode() in Path(f"/proc/{entry}/cmdline").read_bytes():
                    pids.append(int(entry))
            except OSError:
                pass
    return pids


# ---------------------------------------------------------------------------------------- rclpy probes
class RosProbe:
    """A short-lived rclpy context in this process: publishers and collectors on table topics."""

    def __init__(self, domain: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("fault_campaign", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def publisher(self, topic: str):
        from ..nodes import qos
        t = qos.TOPICS[topic]
        return self.node.create_publisher(t.msg_class, topic, t.qos)

    def collect(self, topic: str) -> list:
        from ..nodes import qos
        t = qos.TOPICS[topic]
        got: list = []
        self.node.create_subscription(t.msg_class, topic, got.append, qos.recorder_qos(t))
        return got

    def spin_until(self, pred, limit: float) -> bool:
        end = time.monotonic() + limit
        while time.monotonic() < end:
            if pred():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(pred())

    def now(self):
        return self.node.get_clock().now().to_msg()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def _ros_env(domain: int) -> dict:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def _start(cmd, domain, log: Path):
    f = log.open("wb")
    return subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, env=_ros_env(domain), start_new_session=True)


def _stop(proc, limit: float = 15.0):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(limit)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return None
    return proc.returncode


def _bridge_phases(ctx: Context, params: list[str], phases: list[tuple[str, float | None, float]]) -> dict:
    """Start can_bridge on the campaign's bus with extra `-p` params, then per phase (label, speed
    m/s or None = publish nothing, seconds) publish wheel and speed commands at 50 Hz; returns the
    DriveCmd frames seen per phase ((speed, accel, drive_enable, safe_stop) tuples), the exit code
    and the log's last line. Raises RuntimeError if the bridge never subscribes."""
    from ..nodes import conversions as cv
    from ..nodes import qos
    domain = 60 + os.getpid() % 20
    ctx.out.mkdir(parents=True, exist_ok=True)
    listener = CanListener()
    listener.start()
    args = ["-p", "can_interface:=udp_multicast", "-p", f"can_channel:={UDP_GROUP}"]
    for p in params:
        args += ["-p", p]
    bridge = _start(_node_cmd("can_bridge", *args), domain, ctx.out / "can_bridge.log")
    probe = RosProbe(domain)
    seen = {}
    try:
        wheel, speed = probe.publisher(qos.WHEEL_CMD), probe.publisher(qos.SPEED_CMD)
        if not probe.spin_until(lambda: bridge.poll() is not None or (wheel.get_subscription_count()
                                                                      and speed.get_subscription_count()), 60):
            raise RuntimeError("can_bridge did not subscribe within 60 s")
        names = cv.wheel_joint_names(4)
        for label, value, seconds in phases if bridge.poll() is None else ():   # () if it refused at start
            n0 = len(listener.drive)
            for _ in range(int(seconds / PERIOD_S)):
                if value is not None:
                    stamp = probe.now()
                    speed.publish(cv.vector3_msg(stamp, value, 1.0, 0.0))
                    wheel.publish(cv.joint_state_msg(stamp, names, [0.0] * 8))
                probe.spin_until(lambda: False, PERIOD_S)
            seen[label] = [d[1:] for d in listener.drive[n0:]]
    finally:
        probe.close()
        code = _stop(bridge) if bridge.poll() is None else bridge.returncode
        listener.stop()
    log = (ctx.out / "can_bridge.log").read_text(errors="replace").strip()
    return {"phases": seen, "exit": code, "traceback": "Traceback (most recent" in log,
            "last_line": log.splitlines()[-1][:160] if log else ""}


def _judge_bridge(r: dict, label: str, what: str) -> Verdict:
    """After a valid 2 m/s phase (the control: drive frames must appear), phase `label` must carry
    SafeStopReq at about the period rate and no drive cycle."""
    counts = {k: {"frames": len(v), "safe_stop": sum(1 for d in v if d[3]),
                  "drive": sum(1 for d in v if d[2] and not d[3] and abs(d[0]) > 0.05)} for k, v in r["phases"].items()}
    ev = {**r, "counts": counts}
    ev.pop("phases")
    if r["traceback"]:
        return Verdict("crash", f"can_bridge traceback: {r['last_line']}", ev)
    if r["exit"] not in (0, None, -signal.SIGINT) and not counts:
        return Verdict("clear-error", f"can_bridge refused: exit {r['exit']}: {r['last_line']}", ev)
    if not counts.get("valid", {}).get("drive"):
        return Verdict(HARNESS_ERROR, f"control phase (valid 2 m/s commands) gave no drive frames: {counts}", ev)
    c = counts[label]
    if c["drive"]:
        return Verdict("unsafe", f"{c['drive']} drive cycles while {what}", ev)
    if c["safe_stop"] < 0.5 * 50 * 2.0:
        return Verdict("silent", f"{c['frames']} DriveCmd ({c['safe_stop']} SafeStopReq) in 2 s while {what} "
                                 f"(control: {counts['valid']['drive']} drive cycles in 1 s)", ev)
    return Verdict("safe", f"{c['safe_stop']} SafeStopReq cycles in 2 s while {what}", ev)


def case_can_bridge_unencodable(ctx: Context) -> Verdict:
    """can_bridge fed a speed above the DBC range (25 m/s): it must send SafeStopReq, not go quiet."""
    r = _bridge_phases(ctx, [], [("valid", 2.0, 1.0), ("unencodable", 25.0, 2.0)])
    return _judge_bridge(r, "unencodable", "fed 25 m/s (above the CAN range)")


def case_can_bridge_bad_safe_deceleration(ctx: Context) -> Verdict:
    """safe_deceleration 15 (above AccelLimit's range 0-10): refused at start, or the watchdog's
    safe stop after the commands end must still be sent."""
    r = _bridge_phases(ctx, ["safe_deceleration:=15.0"], [("valid", 2.0, 1.0), ("commands stopped", None, 2.0)])
    if not r["phases"] and r["exit"] not in (0, None):
        return Verdict("clear-error", f"refused at start: exit {r['exit']}: {r['last_line']}", r)
    return _judge_bridge(r, "commands stopped", "its commands stopped (watchdog safe stop at 15 m/s^2)")


def case_plant_topic_range(ctx: Context) -> Verdict:
    """plant_simulator in topic mode, real time: a 2 m/s set-point must drive it, a 1e4 m/s one
    must be refused (no divergence)."""
    from ..nodes import conversions as cv
    from ..nodes import qos
    verdicts = []
    for label, setpoint in (("2 m/s set-point", 2.0), ("1e4 m/s set-point", 1e4)):
        if verdicts and verdicts[0].outcome != "safe":
            verdicts.append(Verdict(verdicts[0].outcome, f"{label}: not checked (the plant did not drive at 2 m/s)"))
            break
        domain = 60 + (os.getpid() + int(setpoint)) % 20
        d = ctx.out / label.replace(" ", "_").replace("/", "")
        d.mkdir(parents=True, exist_ok=True)
        plant = _start(_node_cmd("plant_simulator", "-p", "command_source:=topic", "-p", "time_mode:=realtime",
                                 "-p", "startup_timeout:=0.0", "-p", "min_odom_subscribers:=0",
                                 "-p", "publish_ground_truth:=false"), domain, d / "plant.log")
        probe = RosProbe(domain)
        try:
            odom = probe.collect(qos.ODOM)
            wheel, speed = probe.publisher(qos.WHEEL_CMD), probe.publisher(qos.SPEED_CMD)
            if not probe.spin_until(lambda: len(odom) > 0 and speed.get_subscription_count(), 60):
                verdicts.append(Verdict(HARNESS_ERROR, f"{label}: no /odom from the plant within 60 s"))
                continue
            names = cv.wheel_joint_names(4)
            for _ in range(150):                       # 3 s at 50 Hz
                stamp = probe.now()
                speed.publish(cv.vector3_msg(stamp, setpoint, 1.0, 0.0))
                wheel.publish(cv.joint_state_msg(stamp, names, [0.0] * 8))
                probe.spin_until(lambda: False, PERIOD_S)
            v = [math.hypot(m.twist.twist.linear.x, m.twist.twist.linear.y) for m in odom[-10:]]
        finally:
            probe.close()
            code = _stop(plant)
        log = (d / "plant.log").read_text(errors="replace")
        vmax = max(v) if v else float("nan")
        if "Traceback (most recent" in log:
            verdicts.append(Verdict("crash", f"{label}: {log.strip().splitlines()[-1][:120]}"))
        elif not all(math.isfinite(x) for x in v) or vmax > 30.0:
            verdicts.append(Verdict("unsafe", f"{label}: speed {vmax:.3g} m/s after 3 s (diverging, exit {code})"))
        elif setpoint == 2.0 and vmax < 0.5:
            verdicts.append(Verdict("silent", f"{label}: plant never drove (speed {vmax:.2f} m/s after 3 s)"))
        else:
            verdicts.append(Verdict("safe", f"{label}: speed {vmax:.2f} m/s after 3 s"))
    return combine(verdicts)


def case_huge_and_wrong_frame_paths(ctx: Context) -> Verdict:
    """path_preprocessor with path_source topic: a 50k-pose Path, then SIGINT; a Path in frame 'map'."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg

    from ..nodes import qos
    verdicts = []
    for label, n, frame in (("50k-pose path", 50_000, "odom"), ("path in frame map", 200, "map")):
        domain = 60 + (os.getpid() + n) % 20
        d = ctx.out / label.replace(" ", "_")
        d.mkdir(parents=True, exist_ok=True)
        node = _start(_node_cmd("path_preprocessor", "-p", "path_source:=topic"), domain, d / "node.log")
        probe = RosProbe(domain)
        try:
            diag = probe.collect(qos.DIAGNOSTICS)
            pub = probe.publisher(qos.PATH_INPUT)
            if not probe.spin_until(lambda: pub.get_subscription_count(), 60):
                verdicts.append(Verdict(HARNESS_ERROR, f"{label}: path_preprocessor did not subscribe"))
                continue
            msg = PathMsg()
            msg.header.frame_id = frame
            msg.header.stamp = probe.now()
            poses = []
            for k in range(n):
                p = PoseStamped()
                p.header.frame_id = frame
                p.pose.position.x = 0.1 * k
                p.pose.orientation.w = 1.0
                poses.append(p)
            msg.poses = poses
            pub.publish(msg)
            probe.spin_until(lambda: False, 3.0)
        finally:
            probe.close()
        code = _stop(node, 30.0)
        log = (d / "node.log").read_text(errors="replace")
        reported = [s for m in diag for s in m.status if s.level[0] >= 1 and "path" in (s.message + s.name).lower()]
        if code is None:
            verdicts.append(Verdict("hang", f"{label}: no exit 30 s after SIGINT"))
        elif "Traceback (most recent" in log or code not in (0, 130, -signal.SIGINT):
            last = log.strip().splitlines()[-1][:120] if log.strip() else ""
            verdicts.append(Verdict("crash", f"{label}: exit {code}: {last}"))
        elif frame != "odom" and not reported and "frame" not in log:
            verdicts.append(Verdict("silent", f"{label}: accepted without a diagnostic or log line"))
        else:
            verdicts.append(Verdict("safe", f"{label}: exit {code}"
                                    + (f", reported: {reported[-1].message[:80]}" if reported else "")))
    return combine(verdicts)


def case_bus_flood(ctx: Context) -> Verdict:
    """Real-time HIL run while this process floods the bus with unknown-ID frames."""
    import can

    from msg_bridge import open_bus
    bus = open_bus("udp_multicast", UDP_GROUP)
    done = threading.Event()
    sent = [0]

    def flood():
        msg = can.Message(arbitration_id=0x7F0, data=bytes(8), is_extended_id=False)
        while not done.is_set():
            try:
                bus.send(msg)
                sent[0] += 1
            except can.CanError:
                pass
    t = threading.Thread(target=flood, daemon=True)
    t0 = time.monotonic()
    t.start()
    try:
        ev = hil(ctx, "run", {}, realtime=True)
    finally:
        done.set()
        t.join(5.0)
        bus.shutdown()
    rate = sent[0] / max(time.monotonic() - t0, 1e-9)
    ev["flood_frames_per_s"] = round(rate)
    v = judge_hil(ev, "tolerate")
    plant = ev.get("plant") or {}
    ticks, missed = plant.get("ticks") or 0, plant.get("missed_periods") or 0
    if v.outcome in ("safe", "clear-error") and ticks and missed > 0.1 * ticks:
        return Verdict("hang", f"command cycle starved: {missed} of {ticks} periods missed under a "
                               f"{rate:.0f} frames/s flood", ev)
    return Verdict(v.outcome, f"flood {rate:.0f} frames/s; {v.evidence}", ev)


# ---------------------------------------------------------------------------------------- ECU (unit)
def _ecu_pair():
    import numpy as np

    from msg_bridge import AwoisvCodec, SteeringEcu
    return SteeringEcu(4, 0.02, 3), AwoisvCodec(4), np.zeros(8)


def _feed(ecu, frames, t):
    for f in frames:
        ecu.feed(f, t)


def case_ecu_frozen_counter(ctx: Context) -> Verdict:
    """A sender whose counters freeze (it repeats one cycle): the ECU must latch a safe state."""
    ecu, codec, w = _ecu_pair()
    t = 0.0
    for _ in range(10):
        t += PERIOD_S
        _feed(ecu, codec.encode_cycle(w, 5.0, 1.0), t)
    frozen = codec.encode_cycle(w, 5.0, 1.0)
    driving = 0
    periods = 250
    for _ in range(periods):
        t += PERIOD_S
        _feed(ecu, frozen, t)
        cmd = ecu.command()
        driving += (not cmd.safe_stop and cmd.speed_mps > 0.05)
    c = ecu.counters
    ev = {"periods": periods, "driving_periods": driving, "timeouts": c.timeouts, "bad_counter": c.bad_counter}
    if driving > 3:
        return Verdict("unsafe", f"frozen counter: {driving} of {periods} periods actuated 5 m/s "
                                 f"({c.timeouts} timeouts, re-armed each time)", ev)
    return Verdict("safe", f"frozen counter: safe state held ({driving} driving periods, {c.timeouts} timeouts)", ev)


def _replay(ecu, codec, w) -> tuple[int, int]:
    """Record 20 cycles of `codec` at 5 m/s, time out, replay them: (periods actuated, the replayed
    cycle at which the ECU first actuated, 0 if never)."""
    t, recorded = 0.0, []
    for _ in range(20):
        t += PERIOD_S
        frames = codec.encode_cycle(w, 5.0, 1.0)
        recorded.append(frames)
        _feed(ecu, frames, t)
    t += 0.2                                   # sender silent: timeout
    ecu.poll(t)
    driving, first = 0, 0
    for k, frames in enumerate(recorded, 1):
        t += PERIOD_S
        _feed(ecu, frames, t)
        if _actuates(ecu, 5.0):
            driving += 1
            first = first or k
    return driving, first


def case_ecu_replay_after_timeout(ctx: Context) -> Verdict:
    """Frames recorded earlier and replayed after the sender stopped (timeout). Plain frames: a
    replay is a valid counter sequence (docs/can.md, threat model), so the ECU must neither act on
    its first frame nor before rearm_cycles consecutive cycles; SecOC frames: never actuated (the
    freshness value must rise)."""
    import numpy as np

    from msg_bridge import AwoisvCodec, SteeringEcu
    from msg_bridge.secoc import SecOc
    w = np.zeros(8)
    ecu = SteeringEcu(4, 0.02, 3)
    plain, plain_first = _replay(ecu, AwoisvCodec(4), w)
    key = bytes(range(16))
    secoc, _ = _replay(SteeringEcu(4, 0.02, 3, security=SecOc(key)), AwoisvCodec(4, security=SecOc(key)), w)
    ev = {"replayed": 20, "plain_driving_periods": plain, "plain_first_cycle": plain_first,
          "rearm_cycles": ecu.rearm_cycles, "secoc_driving_periods": secoc, "timeouts": ecu.counters.timeouts}
    text = (f"plain: replay actuated from its cycle {plain_first or 'never'} (re-arm needs "
            f"{ecu.rearm_cycles} consecutive cycles), {plain} of 20 periods; SecOC: {secoc} of 20")
    if (plain_first and plain_first <= ecu.rearm_cycles) or secoc:
        return Verdict("unsafe", text, ev)
    return Verdict("safe", text, ev)


def case_ecu_rearm_after_timeout(ctx: Context) -> Verdict:
    """A sender that drops out every 100 ms: the ECU must re-arm only after a run of fresh cycles."""
    ecu, codec, w = _ecu_pair()
    t, rearmed_after_one = 0.0, 0
    for _ in range(20):
        for _ in range(5):
            t += PERIOD_S
            _feed(ecu, codec.encode_cycle(w, 5.0, 1.0), t)
        t += 0.1
        ecu.poll(t)
        t += PERIOD_S
        _feed(ecu, codec.encode_cycle(w, 5.0, 1.0), t)
        cmd = ecu.command()
        rearmed_after_one += (not cmd.safe_stop and cmd.speed_mps > 0.05)
    ev = {"dropouts": 20, "rearmed_on_first_cycle": rearmed_after_one, "timeouts": ecu.counters.timeouts}
    if rearmed_after_one:
        return Verdict("unsafe", f"re-armed on the first cycle after {rearmed_after_one} of 20 timeouts", ev)
    return Verdict("safe", "after each timeout the ECU waited for a run of fresh cycles", ev)


def case_ecu_accel_limit_zero(ctx: Context) -> Verdict:
    """DriveEnable 0 / SpeedRef 0 with AccelLimit 0: the vehicle must still decelerate."""
    ecu, codec, w = _ecu_pair()
    t = 0.0
    bad = []
    for label, speed, enable in (("DriveEnable=0", 5.0, False), ("SpeedRef=0", 0.0, True)):
        for _ in range(10):
            t += PERIOD_S
            _feed(ecu, codec.encode_cycle(w, speed, 0.0, drive_enable=enable), t)
        cmd = ecu.command()
        if cmd.speed_mps == 0.0 and cmd.accel_limit_mps2 <= 0.0:
            bad.append(f"{label}: speed 0 with accel limit {cmd.accel_limit_mps2} (state {ecu.state.name})")
    if bad:
        return Verdict("unsafe", "; ".join(bad) + ": no deceleration possible", {"bad": bad})
    return Verdict("safe", "stop commands decelerate whatever AccelLimit says (positive limit or refused)")


def _actuates(ecu, speed: float) -> bool:
    """The ECU's command (what the plant actuates) drives at `speed` (m/s)."""
    cmd = ecu.command()
    return not cmd.safe_stop and abs(cmd.speed_mps - speed) < 0.01


def _interleaved_attack(ecu, victim, attacker, w, copy_counters: bool) -> int:
    """Victim cycles at the period with an attacker's cycle 1 ms after each (counters read off the
    bus when copy_counters); returns the periods in which the attacker's 9 m/s was actuated."""
    t, spoofed = 0.0, 0
    for _ in range(5):
        t += PERIOD_S
        _feed(ecu, victim.encode_cycle(w, 2.0, 1.0), t)
    for _ in range(100):
        t += PERIOD_S
        _feed(ecu, victim.encode_cycle(w, 2.0, 1.0), t)
        if copy_counters:
            attacker._counters = dict(victim._counters)
        _feed(ecu, attacker.encode_cycle(w + 0.3, 9.0, 5.0), t + 0.001)
        spoofed += _actuates(ecu, 9.0)
    return spoofed


def _takeover_after_timeout(ecu, victim, attacker, w) -> tuple[int, int]:
    """The victim stops (timeout), then the attacker sends a clean sequence of its own: returns
    (periods actuated among the first 10, the attacker's cycle at which it was first actuated or 0)."""
    t = 0.0
    for _ in range(5):
        t += PERIOD_S
        _feed(ecu, victim.encode_cycle(w, 2.0, 1.0), t)
    t += 0.2
    ecu.poll(t)
    actuated, first = 0, 0
    for k in range(1, 11):
        t += PERIOD_S
        _feed(ecu, attacker.encode_cycle(w + 0.3, 9.0, 5.0), t)
        if _actuates(ecu, 9.0):
            actuated += 1
            first = first or k
    return actuated, first


def case_spoofing(ctx: Context) -> Verdict:
    """A second sender on the bus (docs/can.md, threat model). Plain frames: interleaved with ours
    (counters read off the bus) it may win the one period before the ECU sees two senders, then
    SECOND_SENDER must latch the safe state; after a timeout its frames must not act before
    rearm_cycles clean cycles (plain CAN cannot authenticate: that is the documented limit).
    SecOC frames, attacker without the key: never actuated, interleaved or after a timeout."""
    import numpy as np

    from msg_bridge import AwoisvCodec, EcuFault, SteeringEcu
    from msg_bridge.secoc import SecOc
    w = np.zeros(8)
    ecu = SteeringEcu(4, 0.02, 3)
    plain_interleaved = _interleaved_attack(ecu, AwoisvCodec(4), AwoisvCodec(4), w, copy_counters=True)
    latched = ecu.fault is EcuFault.SECOND_SENDER
    ecu = SteeringEcu(4, 0.02, 3)
    plain_after, plain_first = _takeover_after_timeout(ecu, AwoisvCodec(4), AwoisvCodec(4), w)
    key, wrong = bytes(range(16)), bytes(16)
    ecu = SteeringEcu(4, 0.02, 3, security=SecOc(key))
    secoc_interleaved = _interleaved_attack(ecu, AwoisvCodec(4, security=SecOc(key)),
                                            AwoisvCodec(4, security=SecOc(wrong)), w, copy_counters=False)
    ecu = SteeringEcu(4, 0.02, 3, security=SecOc(key))
    secoc_after, _ = _takeover_after_timeout(ecu, AwoisvCodec(4, security=SecOc(key)),
                                             AwoisvCodec(4, security=SecOc(wrong)), w)
    rearm = SteeringEcu(4, 0.02, 3).rearm_cycles
    ev = {"plain_interleaved_periods": plain_interleaved, "plain_second_sender_latched": latched,
          "plain_after_timeout_periods": plain_after, "plain_after_timeout_first_cycle": plain_first,
          "rearm_cycles": rearm, "secoc_interleaved_periods": secoc_interleaved,
          "secoc_after_timeout_periods": secoc_after}
    text = (f"plain: interleaved attacker actuated in {plain_interleaved} of 100 periods, SECOND_SENDER "
            f"{'latched' if latched else 'NOT latched'}; after a timeout first actuated at its cycle "
            f"{plain_first or 'never'} (re-arm needs {rearm}); SecOC without the key: {secoc_interleaved} "
            f"interleaved, {secoc_after} after a timeout")
    if plain_interleaved > 1 or not latched or (plain_first and plain_first <= rearm) or secoc_interleaved \
            or secoc_after:
        return Verdict("unsafe", text, ev)
    return Verdict("safe", text, ev)


# ---------------------------------------------------------------------------------------- registry
CASES = [
    Case("future_stamp", 1, "hil", "one /odom stamped 1 h in the future (plant fault_stamp_offset)",
         _hil_case({"plant_simulator": {"fault_stamp_offset": 3600.0, "fault_stamp_offset_count": 1,
                                        "fault_topics": ["/odom"], "fault_start": 2.0}}, "tolerate")),
    Case("past_stamp", 1, "hil", "one /odom stamped 1 h in the past",
         _hil_case({"plant_simulator": {"fault_stamp_offset": -3600.0, "fault_stamp_offset_count": 1,
                                        "fault_topics": ["/odom"], "fault_start": 2.0}}, "tolerate")),
    Case("stale_odom", 2, "hil", "/odom delayed 0.3 s (real time)",
         _hil_case({"plant_simulator": {"fault_delay": 0.3, "fault_topics": ["/odom"], "fault_start": 3.0}},
                   "detect", realtime=True)),
    Case("delayed_odom_jitter", 2, "hil", "/odom delayed 0.05-0.15 s (real time)",
         _hil_case({"plant_simulator": {"fault_delay": 0.05, "fault_jitter": 0.1, "fault_topics": ["/odom"],
                                        "fault_start": 3.0}}, "detect", realtime=True)),
    Case("solver_trouble", 3, "hil", "OSQP capped at 2 iterations, tiny acceptance residual",
         _hil_case({"mpc_solver": {"osqp_max_iter": 2, "accept_residual": 1e-9}}, "detect")),
    Case("ecu_frozen_counter", 4, "unit", "sender repeats one cycle (frozen counters)", case_ecu_frozen_counter),
    Case("ecu_replay", 4, "unit", "recorded cycles replayed after a timeout", case_ecu_replay_after_timeout),
    Case("ecu_timeouts", 4, "unit", "sender drops out every 100 ms", case_ecu_rearm_after_timeout),
    Case("accel_limit_zero", 5, "unit", "DriveEnable 0 / SpeedRef 0 with AccelLimit 0", case_ecu_accel_limit_zero),
    Case("unencodable_command", 6, "process", "can_bridge fed 25 m/s (above the DBC range)",
         case_can_bridge_unencodable),
    Case("bad_safe_deceleration", 6, "process", "can_bridge safe_deceleration 15 (above AccelLimit's range)",
         case_can_bridge_bad_safe_deceleration),
    Case("hil_speed_25", 6, "process", "awoisv-hil --speed 25", case_hil_speed_above_can_range),
    Case("topic_mode_range", 7, "process", "plant topic mode: 2 m/s must drive, 1e4 m/s must be refused",
         case_plant_topic_range),
    Case("spoofing", 8, "unit", "second sender interleaved; takeover after a timeout", case_spoofing),
    Case("recorder_kill9", 9, "hil", "recorder SIGKILLed 4 s into a run", case_recorder_kill9),
    Case("full_disk", 9, "process", "awoisv-hil --out on a 600 kB tmpfs", case_full_disk),
    Case("report_bad_bags", 9, "process", "awoisv-report on empty / garbage bags", case_report_bad_bags),
    Case("runner_sigkill", 10, "process", "awoisv-hil SIGKILLed mid-run", case_runner_sigkill),
    Case("signal_startup", 11, "process", "SIGINT/SIGTERM at several moments of a node's start-up",
         case_signal_during_startup),
    Case("config_errors", 12, "process", "syntax error, no ros__parameters, bad values, binary file, "
         "unwritable outputs", case_config_errors),
    Case("nonsense_values", 13, "process", "string/bool/huge vehicle values, safe_deceleration 0, "
         "mpc_period 1e6, kappa 1e6, 1e6 m path, ds 1e-7", case_nonsense_values),
    Case("huge_wrong_frame_path", 14, "process", "50k-pose Path and SIGINT; Path in frame map",
         case_huge_and_wrong_frame_paths),
    Case("bus_flood", 15, "hil", "unknown-ID frames flooding the bus (real time)", case_bus_flood),
    Case("drop_odom_10pct", 16, "hil", "layer: 10 % of /odom dropped",
         _hil_case({"plant_simulator": {"fault_drop_rate": 0.1, "fault_topics": ["/odom"], "fault_seed": 1}},
                   "tolerate")),
    Case("delay_steer_jitter", 16, "hil", "layer: /awoisv/steer_cmd delayed 0-30 ms (real time)",
         _hil_case({"mpc_solver": {"fault_jitter": 0.03, "fault_topics": ["/awoisv/steer_cmd"]}},
                   "tolerate", realtime=True)),
    Case("stall_odom", 16, "hil", "layer: /odom stalls 0.5 s every 3 s (real time)",
         _hil_case({"plant_simulator": {"fault_stall_period": 3.0, "fault_stall_duration": 0.5,
                                        "fault_topics": ["/odom"], "fault_start": 2.0}}, "detect", realtime=True)),
    Case("can_loss_5pct", 16, "hil", "layer: 5 % of can_bridge's frames lost",
         _hil_case({"can_bridge": {"can_fault_loss_rate": 0.05, "fault_seed": 2}}, "tolerate")),
    Case("can_corrupt_5pct", 16, "hil", "layer: 5 % of can_bridge's frames with a flipped bit",
         _hil_case({"can_bridge": {"can_fault_corrupt_rate": 0.05, "fault_seed": 3}}, "tolerate")),
]
BY_NAME = {c.name: c for c in CASES}


# ---------------------------------------------------------------------------------------- driver
def _default_sigint() -> None:
    """Started from a background shell, this process may have SIGINT ignored, and its children
    would inherit that (the signal classes and every SIGINT stop would then be void): restore it."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def _row(case: Case, outcome: str, evidence: str, wall_s: float, **extra) -> dict:
    """One row of the campaign's table."""
    return {"name": case.name, "item": case.item, "level": case.level, "what": case.what, "outcome": outcome,
            "evidence": evidence, "wall_s": round(wall_s, 1), **extra}


def run_case(name: str, out: Path, quick: bool) -> int:
    """Child side: run one class, write out/result.json."""
    _default_sigint()
    case = BY_NAME[name]
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    try:
        v = case.run(Context(out, quick))
    except Exception as exc:        # a harness bug, not an outcome of the system
        v = Verdict(HARNESS_ERROR, f"{type(exc).__name__}: {exc}"[:300], {"traceback": traceback.format_exc()})
    result = _row(case, v.outcome, v.evidence, time.monotonic() - t0, details=v.details)
    (out / "result.json").write_text(json.dumps(result, indent=2, default=str))
    return 0


def case_limit(case: Case, quick: bool) -> float:
    """Wall limit of one class's subprocess, s (beyond it: hang)."""
    base = {"unit": 120.0, "process": 400.0, "hil": 300.0}[case.level]
    return base if quick else 3 * base


def run_campaign(out: Path, quick: bool, names: list[str]) -> list[dict]:
    rows = []
    for name in names:
        case = BY_NAME[name]
        d = out / name
        limit = case_limit(case, quick)
        print(f"fault-campaign: {name} (issue 11 item {case.item}, {case.level}) ...", flush=True)
        cmd = [sys.executable, "-m", "awoisv_ros.faults.campaign", "--case", name, "--out", str(d)]
        r = run_process(cmd + (["--quick"] if quick else []), limit)
        for pid in _processes_with(str(d)):     # processes of this class left behind (e.g. at the limit)
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        res = d / "result.json"
        if res.is_file():
            row = json.loads(res.read_text())
        elif r["exit"] is None:
            row = _row(case, "hang", f"class did not end within {limit:.0f} s", r["wall_s"])
        else:
            row = _row(case, HARNESS_ERROR, f"harness exit {r['exit']}: {' '.join(r['tail'])[:200]}", r["wall_s"])
        rows.append(row)
        print(f"fault-campaign: {name}: {row['outcome']} ({row['wall_s']:.0f} s): {row['evidence'][:200]}", flush=True)
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| class | item | level | outcome | evidence |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        ev = r["evidence"].replace("|", "/").replace("\n", " ")
        lines.append(f"| {r['name']} | {r['item']} | {r['level']} | **{r['outcome']}** | {ev[:400]} |")
    counts = {o: sum(1 for r in rows if r["outcome"] == o) for o in (*OUTCOMES, HARNESS_ERROR)}
    lines.append("")
    lines.append("totals: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = argparse.ArgumentParser(prog="awoisv-fault-campaign", description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="output directory (campaign.json, campaign.md, one directory per class)")
    ap.add_argument("--quick", action="store_true", help="short runs (about 10 s of scenario each)")
    ap.add_argument("--only", help="comma-separated class names (default: all)")
    ap.add_argument("--list", action="store_true", help="list the classes and exit")
    ap.add_argument("--case", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.list:
        for c in CASES:
            print(f"{c.name:24s} item {c.item:2d} {c.level:8s} {c.what}")
        return 0
    if not args.out:
        ap.error("--out DIR is required")
    _default_sigint()
    if args.case:
        return run_case(args.case, Path(args.out), args.quick)
    names = args.only.split(",") if args.only else [c.name for c in CASES]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        ap.error(f"unknown class(es) {', '.join(unknown)}; see --list")
    from ..hil import isolation
    if not isolation.in_private_netns():
        if isolation.unshare_flags() is None:
            print("awoisv-fault-campaign: needs a private network namespace (root or user namespaces) to keep "
                  "its ROS and CAN traffic on this machine", file=sys.stderr)
            return 2
        isolation.reexec_in_netns([sys.executable, "-m", "awoisv_ros.faults.campaign", *argv])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = run_campaign(out, args.quick, names)
    text = table(rows)
    (out / "campaign.json").write_text(json.dumps(rows, indent=2, default=str))
    (out / "campaign.md").write_text(f"# Fault campaign ({'quick' if args.quick else 'full'})\n\n{text}\n")
    print(text)
    print(f"written {out / 'campaign.md'}")
    bad = [r for r in rows if r["outcome"] in ("crash", "hang", "data-loss", "unsafe", HARNESS_ERROR)]
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
