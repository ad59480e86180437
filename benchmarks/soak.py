"""Soak benchmark: Case 3 looped for a long real-time HIL run at 50 Hz.

    python -m benchmarks.soak [--minutes 30] [--separate] [--out results/bench]

Runs awoisv-hil in real time (the script re-executes itself in a private network namespace like
the runner) on Case 3's path repeated end to end as one scenario (the same segments, standstill
only at the very start and end), long enough for `minutes` of wall time, and reports:
- missed 20 ms periods at the ECU by cause (benchmarks.ros_latency.missed_by_cause); the target is
  none caused by the tracker (no cycle for a state, or a cycle later than the period);
- memory: the resident set (VmRSS) of every process of the run (runner and nodes), sampled every
  `--sample-period` s, with its least-squares slope in MB/h after the first `--warmup` s (target:
  flat, i.e. no growth that would add up over a long run; the figure is printed next to the
  spread of the samples so the slope can be judged against the noise);
- the bag: readable from start to end, the message count of each periodic topic next to the
  plant's period count, and the /odom samples path_preprocessor received that the bag lacks
  (samples lost by the recorder).
Writes soak.json into --out. A benchmark, not a test: the figures depend on the machine's load.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import yaml

from awoisv_ros.bag.reader import read_run
from awoisv_ros.frenet import load_scenario
from awoisv_ros.hil import isolation
from awoisv_ros.hil.runner import HilOptions, run_hil
from awoisv_ros.resources import config_file
from benchmarks.ros_latency import missed_by_cause

PERIOD_MS = 20.0
PERIODIC_TOPICS = ("/odom", "/awoisv/ground_truth", "/awoisv/wheel_state",
                   "/awoisv/reference_horizon", "/awoisv/steer_cmd", "/awoisv/speed_cmd",
                   "/awoisv/mpc_status", "/awoisv/wheel_cmd")


def looped_case3(directory: Path, minutes: float) -> Path:
    """Case 3's segments repeated so the scenario lasts longer than `minutes` (its time limit
    `minutes` + 1 min); returns the scenario file."""
    base = yaml.safe_load(config_file("scenarios/case3.yaml").read_text())
    lap = load_scenario("case3").nominal_duration
    laps = max(1, math.ceil(minutes * 60.0 / lap) + 1)
    data = {**base, "name": "case3_looped", "description": f"Case 3's path {laps} times end to end (soak)",
            "segments": base["segments"] * laps}
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "case3_looped.yaml"
    path.write_text(yaml.safe_dump({**data, "stop": {"at": "end_of_path", "time_factor": 10.0}}, sort_keys=False))
    return path


def _children(root: int) -> dict[int, str]:
    """pid -> name of every live descendant of `root` (from /proc/*/stat), and root itself."""
    parent, names = {}, {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            cmd = Path(f"/proc/{entry}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        parent[int(entry)] = int(stat.rsplit(")", 1)[1].split()[1])
        args = [a.decode(errors="replace") for a in cmd if a]
        mod = next((args[i + 1] for i, a in enumerate(args[:-1]) if a == "-m"), args[0] if args else "?")
        if mod == "awoisv_ros.nodes.compose":
            rest = args[args.index(mod) + 1:]
            rest = rest[:rest.index("--ros-args")] if "--ros-args" in rest else rest
            mod = "compose(" + ",".join(rest) + ")"
        names[int(entry)] = mod.rsplit(".", 1)[-1] if not mod.startswith("compose(") else mod
    out, frontier = {root: "runner"}, [root]
    while frontier:
        p = frontier.pop()
        for child, par in parent.items():
            if par == p and child not in out:
                out[child] = names.get(child, "?")
                frontier.append(child)
    return out


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


class RssSampler(threading.Thread):
    """Samples the RSS (MB) of this process and its descendants every `period` s."""

    def __init__(self, period: float):
        super().__init__(daemon=True, name="rss-sampler")
        self.period, self.t0 = period, time.monotonic()
        self.samples: dict[str, list[tuple[float, float]]] = {}
        self._done = threading.Event()

    def run(self) -> None:
        while not self._done.is_set():
            t = time.monotonic() - self.t0
            for pid, name in _children(os.getpid()).items():
                rss = _rss_mb(pid)
                if rss is not None and name not in ("sh", "unshare", "?"):
                    self.samples.setdefault(f"{name}[{pid}]", []).append((t, rss))
            self._done.wait(self.period)

    def stop(self) -> None:
        self._done.set()
        self.join()

    def slopes(self, warmup: float) -> dict:
        """Per process: samples, first/last/max RSS (MB), slope after the warm-up (MB/h)."""
        out = {}
        for name, rows in self.samples.items():
            a = np.array(rows)
            late = a[a[:, 0] >= warmup] if a[-1, 0] >= warmup + 2 * self.period else a
            slope = float(np.polyfit(late[:, 0], late[:, 1], 1)[0] * 3600.0) if len(late) >= 3 else math.nan
            out[name] = {"samples": int(len(a)), "first_mb": round(float(a[0, 1]), 1),
                         "last_mb": round(float(a[-1, 1]), 1), "max_mb": round(float(a[:, 1].max()), 1),
                         "spread_after_warmup_mb": round(float(np.ptp(late[:, 1])), 2),
                         "slope_mb_per_h": round(slope, 2)}
        return out


def soak(minutes: float, out_dir: Path, compose_tracker: bool, sample_period: float, warmup: float) -> dict:
    scenario = looped_case3(out_dir / "soak_runs", minutes)
    sampler = RssSampler(sample_period)
    sampler.start()
    load_before = os.getloadavg()
    try:
        result = run_hil(HilOptions(scenario=str(scenario), duration=minutes * 60.0, realtime=True,
                                    out=str(out_dir / "soak_runs"), report=False,
                                    compose_tracker=compose_tracker), log=print)
    finally:
        sampler.stop()
    load_after = os.getloadavg()
    run_dir = Path(result.run_dir)
    can = json.loads((run_dir / "can_bridge_stats.json").read_text()) \
        if (run_dir / "can_bridge_stats.json").is_file() else {}
    latency = dict(zip(can.get("latency_stamp_ns", []), can.get("latency_ms", [])))
    plant = result.plant
    ticks = int(plant.get("ticks") or 0)
    causes = missed_by_cause(plant.get("timing_events", []), latency, PERIOD_MS)
    bag: dict = {"path": result.bag}
    try:
        run = read_run(result.bag)
        bag.update(readable=True, counts={t: run.counts.get(t, 0) for t in PERIODIC_TOPICS},
                   count_minus_ticks={t: run.counts.get(t, 0) - ticks for t in PERIODIC_TOPICS})
        pre_file = run_dir / "path_preprocessor_stats.json"
        odom = run.get("/odom")
        if pre_file.is_file() and odom is not None:   # what the tracker got that the bag lacks
            received = set(json.loads(pre_file.read_text()).get("stamp_ns", []))
            bag["odom_received_by_tracker"] = len(received)
            bag["odom_received_by_tracker_not_in_bag"] = len(received - set(odom.stamp_ns.tolist()))
    except Exception as exc:    # an unreadable bag is a finding of the soak, reported as such
        bag.update(readable=False, error=f"{type(exc).__name__}: {exc}")
    return {
        "minutes": minutes, "layout": "tracker composed" if compose_tracker else "one process per node",
        "finished": result.finished, "ok": result.ok, "wall_time_s": result.wall_time_s,
        "sim_time_s": result.sim_time_s, "plant_ticks": ticks, "missed_periods": plant.get("missed_periods"),
        "missed_periods_by_cause": causes,
        "missed_by_tracker": causes["tracker_late"] + causes["no_cycle"],
        "plant_skipped_periods": plant.get("skipped_periods"), "plant_overruns": plant.get("overruns"),
        "timing_events_dropped": plant.get("timing_events_dropped"),
        "latency_samples": len(latency),
        "latency_median_ms": float(np.median(list(latency.values()))) if latency else None,
        "latency_p99_ms": float(np.percentile(list(latency.values()), 99)) if latency else None,
        "rss": sampler.slopes(warmup),
        "rss_samples": {name: [[round(t, 1), mb] for t, mb in rows] for name, rows in sampler.samples.items()},
        "bag": bag, "deaths": result.deaths, "errors": result.errors,
        "load_average_1min": [round(load_before[0], 2), round(load_after[0], 2)], "cpus": os.cpu_count(),
        "run_dir": result.run_dir,
    }


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = argparse.ArgumentParser(prog="benchmarks.soak", description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0, help="real-time run length, min (default 30)")
    ap.add_argument("--separate", action="store_true",
                    help="every node its own process (default: the tracker composed, the low-latency layout)")
    ap.add_argument("--sample-period", type=float, default=5.0, help="RSS sampling period, s")
    ap.add_argument("--warmup", type=float, default=30.0, help="RSS slope ignores the first this many s")
    ap.add_argument("--out", default="results/bench", help="output directory (soak.json)")
    args = ap.parse_args(argv)
    if not isolation.in_private_netns() and isolation.unshare_flags() is not None:
        isolation.reexec_in_netns([sys.executable, "-m", "benchmarks.soak", *argv])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    r = soak(args.minutes, out, not args.separate, args.sample_period, args.warmup)
    (out / "soak.json").write_text(json.dumps(r, indent=2, default=str))
    print(f"soak: {r['minutes']:g} min, {r['layout']}: {'finished' if r['finished'] else 'NOT finished'} "
          f"(ok {r['ok']}), {r['plant_ticks']} periods, missed periods {r['missed_periods']} "
          f"{r['missed_periods_by_cause']} (by the tracker: {r['missed_by_tracker']}), plant skipped "
          f"{r['plant_skipped_periods']}, overruns {r['plant_overruns']}; latency median "
          f"{r['latency_median_ms']} ms, p99 {r['latency_p99_ms']} ms; load {r['load_average_1min']}")
    for name, m in sorted(r["rss"].items()):
        print(f"soak: RSS {name}: {m['first_mb']} -> {m['last_mb']} MB (max {m['max_mb']}), slope "
              f"{m['slope_mb_per_h']} MB/h after warm-up (spread {m['spread_after_warmup_mb']} MB, "
              f"{m['samples']} samples)")
    bag = r["bag"]
    if bag.get("readable"):
        print(f"soak: bag readable; count - periods per topic: {bag['count_minus_ticks']}; /odom samples the "
              f"tracker received but the bag lacks: {bag.get('odom_received_by_tracker_not_in_bag')} of "
              f"{bag.get('odom_received_by_tracker')}")
    else:
        print(f"soak: bag NOT readable: {bag.get('error')}")
    for d in r["deaths"]:
        print(f"soak: process {d['process']} died (exit code {d['exit_code']})")
    for e in r["errors"]:
        print(f"soak: error diagnostic: {e}")
    print(f"written {out / 'soak.json'}")
    return 0 if r["ok"] and bag.get("readable") else 1


if __name__ == "__main__":
    raise SystemExit(main())
