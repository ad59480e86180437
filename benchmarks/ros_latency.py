"""ROS loop timing benchmark: odometry-in -> CAN-frame-out latency and missed 20 ms periods.

    python -m benchmarks.ros_latency [--duration 180] [--layout both] [--hosts both] [--out results/bench]

Runs the HIL system in real time at 50 Hz (awoisv-hil --realtime: every node its own process,
CAN over udp_multicast inside a private network namespace; the script re-executes itself in one
like the runner) for `duration` seconds on a closed circuit (or a given scenario, which may end
earlier: Case 3 lasts about 85 s), per layout on one host and on two (awoisv-hil --two-hosts: the
plant and the recorder on a vehicle host behind a veth link), and reports, per control cycle
computed by the controller:
- latency: from the /odom stamp (the plant's publication time) to the end of the DriveCmd send
  in can_bridge (median, p99, max), and the same minus the controller's step time (what the ROS
  layer itself adds: DDS hops, message conversion, CAN encoding);
- latency from odometry-in: from the arrival of the odometry in path_preprocessor (its
  callback, wall clock) to the same end of the CAN cycle: the tracker's own loop, without the
  plant's publication and the DDS transport to the tracker;
- deadline misses of the ROS loop: odometry samples answered by no controller cycle or by one
  later than the 20 ms period (from the bag and the latency log);
- missed periods as the plant sees them: 20 ms periods in which the ECU received no complete
  command cycle (these also grow when the plant itself is late: its overruns shorten the next
  period), each attributed to a cause from the plant's timing record: no cycle for that state
  (lost on the way to the tracker or not answered), a cycle later than the period from the
  state's stamp (the tracker), the plant (it published the state so late after its tick that
  the cycle, on time from the stamp, missed the period) or the CAN delivery (the cycle was sent
  within the period but reached the ECU after it); periods the plant itself skipped in a stall
  longer than a period are counted apart;
- stages: per answered state, the time from one node's receive of it to the next node's (that
  node's work, its publication and the hop), from the stamp to path_preprocessor and from
  can_bridge's receive to the end of the CAN cycle (each tracker node logs its input receive
  times into its stats file in real time);
- plant overruns (periods the plant published late), CPU per node and the load average.
Targets (issue 12, TARGETS), printed next to each run's figures, for the latency from the /odom
stamp and from odometry-in: one process per node median <= 3 ms, p99 <= 6 ms and no period
missed because of the tracker (no cycle for a state, or a cycle later than the period); the
composed tracker median <= 1.5 ms.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np
import yaml

from awoisv_ros.bag.reader import read_run
from awoisv_ros.closed_loop.bench import libraries_text, machine_info, python_speed_ms, python_speed_text
from awoisv_ros.hil import isolation
from awoisv_ros.hil.runner import PLANT_RT_PRIORITY, TRACKER_RT_PRIORITY, HilOptions, run_hil

TARGETS = {"one process per node": {"median_ms": 3.0, "p99_ms": 6.0, "missed_by_tracker": 0},
           "tracker composed": {"median_ms": 1.5}}


def target_checks(run: dict) -> list[dict]:
    """The run's layout's TARGETS: {figure, target, value, met}, the latencies from the stamp and
    from odometry-in each checked (the two-host runs against their layout's targets too)."""
    layout = run["layout"].split(",")[0]
    checks = []
    for key, bound in TARGETS.get(layout, {}).items():
        if key == "missed_by_tracker":
            value = run["missed_periods_by_cause"]["no_cycle"] + run["missed_periods_by_cause"]["tracker_late"]
            checks.append({"figure": "periods missed by the tracker", "target": bound, "value": value,
                           "met": value <= bound})
            continue
        for source, lat in (("from the stamp", run["latency"]), ("from odometry-in", run["latency_from_odometry_in"])):
            value = lat.get(key)
            checks.append({"figure": f"latency {key.removesuffix('_ms')} {source} (ms)", "target": bound,
                           "value": value, "met": value is not None and value <= bound})
    return checks
# A closed circuit (so the run lasts as long as asked: case3 ends after about 85 s): two 50 m
# straights joined by 180 deg turns of R 25 m with 20 m clothoid entries and exits, 5 m/s.
_TURN = [{"type": "clothoid", "length": 20.0, "kappa_start": 0.0, "kappa_end": 0.04},
         {"type": "arc", "radius": 25.0, "direction": "left", "angle_deg": 180.0 - 2 * 22.918311805232928},
         {"type": "clothoid", "length": 20.0, "kappa_start": 0.04, "kappa_end": 0.0}]
CIRCUIT = {"name": "latency_circuit", "description": "closed circuit for the ROS latency benchmark",
           "speed": 5.0, "closed": True, "ds": 0.05, "start": {"x": 0.0, "y": 0.0, "heading_deg": 0.0},
           "initial": {"s": 0.0, "d": 0.0, "e_psi_deg": 0.0},
           "segments": [{"type": "straight", "length": 50.0}, *_TURN, {"type": "straight", "length": 50.0}, *_TURN]}


def circuit_file(directory: Path, duration: float) -> Path:
    """The benchmark circuit as a scenario file whose time limit exceeds `duration` (s)."""
    from awoisv_ros.frenet import load_scenario
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "latency_circuit.yaml"
    path.write_text(yaml.safe_dump({**CIRCUIT, "stop": {"at": "end_of_path", "time_factor": 1.0}}))
    lap = load_scenario(path).nominal_duration
    path.write_text(yaml.safe_dump({**CIRCUIT, "stop": {"at": "end_of_path",
                                                         "time_factor": float(duration / lap + 2.0)}}))
    return path


def _stats(values_ms) -> dict:
    a = np.asarray(values_ms, dtype=float)
    if a.size == 0:
        return {}
    return {"samples": int(a.size), "median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)),
            "max_ms": float(a.max())}


def _stats_file(run_dir, name: str) -> dict:
    """A node's stats JSON in the run directory ({} if the node wrote none)."""
    path = Path(run_dir) / name
    return json.loads(path.read_text()) if path.is_file() else {}


def missed_by_cause(events, latency_ms: dict, period_ms: float) -> dict:
    """Count the plant's missed-period records (plant_stats.json 'timing_events') by cause;
    latency_ms: odometry stamp (ns) -> latency of its cycle from the stamp to the last frame."""
    causes = {"no_cycle": 0, "tracker_late": 0, "plant_published_late": 0, "can_delivery": 0}
    for event in events:
        if not event["missed"]:
            continue
        latency = latency_ms.get(event["stamp_ns"])
        if event["publish_late_ms"] >= period_ms:   # out after its period ended: no cycle could make it
            causes["plant_published_late"] += 1
        elif latency is None:     # the state did not reach the tracker, or it computed no cycle from it
            causes["no_cycle"] += 1
        elif latency > period_ms:
            causes["tracker_late"] += 1
        elif event["publish_late_ms"] + latency > period_ms:
            causes["plant_published_late"] += 1
        else:
            causes["can_delivery"] += 1
    return causes


def answered_states(odom_stamps, latency_ms: dict, period_ms: float):
    """(cycles, states without a cycle, cycles later than the period) of the states the plant
    published (odom_stamps, ns: from the bag and from path_preprocessor's receive log, so a bag
    that missed the start of a tracker topic turns no cycle into a miss); latency_ms: can_bridge's
    log, command stamp (ns) -> ms to the last frame. The watchdog's safe-stop cycles carry their
    own time, not a state's stamp, and are left out."""
    cycles = sorted(s for s in latency_ms if s in odom_stamps)
    no_cycle = sorted(set(odom_stamps) - set(cycles))
    return cycles, no_cycle, [s for s in cycles if latency_ms[s] > period_ms]


HOPS = ("plant -> path_preprocessor", "path_preprocessor -> mpc_solver", "mpc_solver -> wheel_angles",
        "wheel_angles -> can_bridge", "can_bridge -> last frame")


def hops(cycles, received: dict, latency_ms: dict) -> dict:
    """Per-stage times (ms) of the answered states `cycles` (odometry stamps, ns) along the chain:
    `received` maps each node (path_preprocessor, mpc_solver, wheel_angles, can_bridge) to its
    {stamp: wall-clock receive time, ns} log; a stage runs from one node's receive to the next
    node's (that node's work, its publication and the hop; in-process hand-over when composed),
    the first from the stamp (the plant's publication and the DDS hop), the last to the end of the
    CAN cycle. States missing from a log are left out of the stages it bounds."""
    order = ("path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge")
    out = {}
    for k, name in enumerate(HOPS):
        values = []
        for s in cycles:
            start = s if k == 0 else received[order[k - 1]].get(s)
            end = received[order[k]].get(s) if k < len(order) else s + latency_ms[s] * 1e6
            if start is not None and end is not None:
                values.append((end - start) * 1e-6)
        out[name] = _stats(values)
    return out


def measure(duration: float, out_dir: Path, compose_tracker: bool = False, scenario: str = "case3",
            niceness: int = 0, rt_priority: int = TRACKER_RT_PRIORITY,
            plant_rt_priority: int | None = None, progress: bool | None = False, two_hosts: bool = False) -> dict:
    """One real-time run and its timing figures; progress: the runner's scenario-time bar on stderr
    (None: only on a terminal); two_hosts: the vehicle side on its own host across a veth link."""
    load_before, speed_before = os.getloadavg(), python_speed_ms()
    result = run_hil(HilOptions(scenario=scenario, duration=duration, realtime=True, out=str(out_dir),
                                report=False, compose_tracker=compose_tracker, niceness=niceness,
                                rt_priority=rt_priority, plant_rt_priority=plant_rt_priority,
                                progress=progress, two_hosts=two_hosts),
                     log=lambda *a: None)
    load_after, speed_after = os.getloadavg(), python_speed_ms()
    can = _stats_file(result.run_dir, "can_bridge_stats.json")
    latency = dict(zip(can.get("latency_stamp_ns", []), can.get("latency_ms", [])))
    pre = _stats_file(result.run_dir, "path_preprocessor_stats.json")
    received = dict(zip(pre.get("stamp_ns", []), pre.get("receive_ns", [])))
    mpc, wheels = (_stats_file(result.run_dir, f"{n}_stats.json") for n in ("mpc_solver", "wheel_angles"))
    node_received = {"path_preprocessor": received,
                     "mpc_solver": dict(zip(mpc.get("stamp_ns", []), mpc.get("receive_ns", []))),
                     "wheel_angles": dict(zip(wheels.get("stamp_ns", []), wheels.get("receive_ns", []))),
                     "can_bridge": dict(zip(can.get("receive_stamp_ns", []), can.get("receive_ns", [])))}
    run = read_run(result.bag)
    status = run.get("/awoisv/mpc_status")
    step_ms = dict(zip(status.stamp_ns.tolist(), (status["step_time_s"] * 1e3).tolist())) if status else {}
    prepared = status["prepared"] > 0 if status else np.zeros(0, dtype=bool)   # (a float column)
    ahead = status["prepare_time_s"] > 0 if status else np.zeros(0, dtype=bool)
    odom = run.get("/odom")
    odom_stamps = set(odom.stamp_ns.tolist() if odom else []) | set(received)
    period_ms = 20.0
    cycles, no_cycle, late = answered_states(odom_stamps, latency, period_ms)
    stepped = [s for s in cycles if s in step_ms]          # cycles whose controller status the bag holds
    plant = result.plant
    events = plant.get("timing_events", [])
    ticks = max(plant.get("ticks", 0), 1)
    return {
        "scenario": scenario, "duration_s": duration, "layout": ("tracker composed" if compose_tracker
                                                                 else "one process per node")
        + (", two hosts" if two_hosts else ""), "isolation": result.mode, "hosts": result.hosts, "link": result.link,
        "latency": _stats([latency[s] for s in cycles]),
        "latency_minus_controller_step": _stats([latency[s] - step_ms[s] for s in stepped]),
        "latency_from_odometry_in": _stats([latency[s] - (received[s] - s) * 1e-6
                                            for s in cycles if s in received]),
        "controller_step": _stats([step_ms[s] for s in stepped]),
        "controller_prepare": _stats(status["prepare_time_s"][ahead] * 1e3 if status else []),
        "prepared_steps": int(prepared.sum()), "controller_steps": int(prepared.size),
        "stages": hops(cycles, node_received, latency),
        "deadline_misses": len(no_cycle) + len(late), "odometry_without_cycle": len(no_cycle),
        "cycles_later_than_period": len(late), "odometry_samples": len(odom_stamps),
        "missed_periods": plant.get("missed_periods"),
        "missed_periods_by_cause": missed_by_cause(events, latency, period_ms),
        "missed_period_events": [e for e in events if e["missed"]],
        "plant_skipped_periods": plant.get("skipped_periods"),
        "plant_timing_events_dropped": plant.get("timing_events_dropped"),
        "plant_ticks": plant.get("ticks"),
        "plant_overruns": plant.get("overruns"), "plant_max_late_ms": plant.get("max_late_ms"),
        "ecu_timeouts": plant.get("timeouts"), "safe_stop_cycles": can.get("safe_stop_cycles"),
        "cpu_ms_per_period": {k: round(v / ticks * 1e3, 3) for k, v in result.cpu_s.items()},
        "load_average_1min": [round(load_before[0], 2), round(load_after[0], 2)], "cpus": os.cpu_count(),
        "python_speed_ms": [round(speed_before, 2), round(speed_after, 2)],
        "cpu_latency_request": result.cpu_latency_request, "tracker_scheduling": result.tracker_scheduling,
        "plant_scheduling": result.plant_scheduling,
        "niceness": niceness if os.geteuid() == 0 or niceness >= 0 else 0,
        "node_deaths": result.deaths, "run_dir": result.run_dir,
    }


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(prog="ros_latency", description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=180.0, help="real-time run length, s (default 180)")
    ap.add_argument("--scenario", default="circuit",
                    help="'circuit' (closed track, runs as long as --duration) or a scenario name/file")
    ap.add_argument("--out", default="results/bench",
                    help="output directory (ros_latency.json) or a .json file path")
    ap.add_argument("--nice", type=int, default=0,
                    help="nice increment of the node processes, e.g. -5 to favour the loop over background "
                         "load (negative values need root; CFS, not a real-time scheduler)")
    ap.add_argument("--rt-priority", type=int, default=TRACKER_RT_PRIORITY,
                    help=f"SCHED_FIFO priority of the tracker processes, 0 = normal scheduling (default "
                         f"{TRACKER_RT_PRIORITY}; needs root or an RLIMIT_RTPRIO)")
    ap.add_argument("--plant-rt-priority", type=int,
                    help=f"SCHED_FIFO priority of the plant when the tracker has one, below it; 0 = normal "
                         f"scheduling (default {PLANT_RT_PRIORITY}, or one below a lower tracker priority)")
    ap.add_argument("--layout", choices=("separate", "composed", "both"), default="both",
                    help="separate: every node its own process; composed: path_preprocessor..can_bridge in "
                         "one process (in-process hand-over), recorder and plant separate; both (default)")
    ap.add_argument("--hosts", choices=("one", "two", "both"), default="both",
                    help="one: every process on this host; two: plant_simulator and recorder on a vehicle host "
                         "joined by a veth pair (awoisv-hil --two-hosts); both (default): each layout on one, "
                         "then on two hosts")
    ap.add_argument("--no-progress", action="store_true",
                    help="no progress bar (scenario time per run on stderr, shown only on a terminal)")
    argv = sys.argv[1:] if argv is None else list(argv)
    args = ap.parse_args(argv)
    if not isolation.in_private_netns() and isolation.unshare_flags() is not None:
        isolation.reexec_in_netns([sys.executable, "-m", "benchmarks.ros_latency", *argv])
    out = Path(args.out)
    if out.suffix != ".json":
        out = out / "ros_latency.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    if args.scenario == "circuit":
        args.scenario = str(circuit_file(out.parent / "ros_latency_runs", args.duration))
    layouts = {"separate": [False], "composed": [True], "both": [False, True]}[args.layout]
    hosts = {"one": [False], "two": [True], "both": [False, True]}[args.hosts]
    plan = [(composed, two) for composed in layouts for two in hosts]
    runs = []
    for i, (composed, two) in enumerate(plan, start=1):
        print(f"ros_latency: run {i}/{len(plan)}, {'tracker composed' if composed else 'one process per node'}"
              f"{', two hosts' if two else ''}, {args.duration:g} s in real time", file=sys.stderr, flush=True)
        runs.append(measure(args.duration, out.parent / "ros_latency_runs", composed, args.scenario, args.nice,
                            args.rt_priority, args.plant_rt_priority, progress=False if args.no_progress else None,
                            two_hosts=two))
    for r in runs:
        r["targets"] = target_checks(r)
    report = {"targets": TARGETS, "machine": machine_info(), "runs": runs}
    out.write_text(json.dumps(report, indent=2))
    print(f"Python {report['machine']['python']}; {libraries_text(report['machine'])}")
    for r in runs:
        lat, ros, rin = r["latency"], r["latency_minus_controller_step"], r["latency_from_odometry_in"]
        print(f"{r['layout']}: latency median {lat.get('median_ms', float('nan')):.2f} ms, p99 "
              f"{lat.get('p99_ms', float('nan')):.2f} ms, max {lat.get('max_ms', float('nan')):.2f} ms "
              f"(ROS layer without the controller step: median {ros.get('median_ms', float('nan')):.2f} ms; "
              f"from odometry-in: median {rin.get('median_ms', float('nan')):.2f}, p99 "
              f"{rin.get('p99_ms', float('nan')):.2f} ms); CPU latency request {r['cpu_latency_request']}, tracker "
              f"{r['tracker_scheduling']}, plant {r['plant_scheduling']}; "
              f"deadline misses {r['deadline_misses']} of {r['odometry_samples']}; plant: missed periods "
              f"{r['missed_periods']} {r['missed_periods_by_cause']}, overruns {r['plant_overruns']} of "
              f"{r['plant_ticks']}; nice {r['niceness']}; "
              f"load {r['load_average_1min']}; {python_speed_text(r['python_speed_ms'])}")
        step, prep = r["controller_step"], r["controller_prepare"]
        print("  stages, median / p99 ms: " + "; ".join(
            f"{name} {st['median_ms']:.2f} / {st['p99_ms']:.2f}" for name, st in r["stages"].items() if st)
            + (f" (controller step {step['median_ms']:.2f} / {step['p99_ms']:.2f}" if step else "")
            + (f"; its preparation after the previous command {prep['median_ms']:.2f} / {prep['p99_ms']:.2f}, "
               f"used in {r['prepared_steps']} of {r['controller_steps']} steps" if prep else "")
            + (")" if step else ""))
        for c in r["targets"]:
            value = "n/a" if c["value"] is None else f"{c['value']:.2f}".rstrip("0").rstrip(".")
            print(f"  target: {c['figure']} <= {c['target']:g}: {value} ({'met' if c['met'] else 'NOT met'})")
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
