"""Cost of authenticated CAN frames: encode (tracker) + verify (ECU) per command cycle, none vs secoc.

    python -m benchmarks.can_secoc [--cycles 5000] [--axles 4] [--out DIR]

One cycle = SteerCmd_Axle1..N and DriveCmd encoded by AwoisvCodec and fed to a SteeringEcu
(decode, CRC or MAC check, counter rule, assembly), timed with time.perf_counter_ns. Prints the
median and p99 per cycle in microseconds for each mode and the ratio of the medians; with --out,
writes them to DIR/can_secoc.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from msg_bridge import AwoisvCodec, EcuState, SteeringEcu
from msg_bridge.secoc import SecOc

PERIOD_S = 0.02


def measure(security: str, cycles: int, n_axles: int) -> dict:
    """Per-cycle encode, verify and total times [us] (arrays) of one mode."""
    key = bytes(range(16))
    tx = SecOc(key) if security == "secoc" else None
    rx = SecOc(key) if security == "secoc" else None
    enc, ecu = AwoisvCodec(n_axles, security=tx), SteeringEcu(n_axles, security=rx)
    rng = np.random.default_rng(0)
    angles = rng.uniform(-0.5, 0.5, size=(cycles, 2 * n_axles))
    t_enc = np.empty(cycles)
    t_ver = np.empty(cycles)
    for k in range(cycles):
        t0 = time.perf_counter_ns()
        frames = enc.encode_cycle(angles[k], 5.0, 1.0)
        t1 = time.perf_counter_ns()
        for f in frames:
            ecu.feed(f, k * PERIOD_S)
        t2 = time.perf_counter_ns()
        t_enc[k], t_ver[k] = (t1 - t0) * 1e-3, (t2 - t1) * 1e-3
    if ecu.state is not EcuState.OK or ecu.counters.accepted != cycles * (n_axles + 1):
        raise RuntimeError(f"{security}: the ECU did not accept every frame ({ecu.counters})")
    return {"encode": t_enc, "verify": t_ver, "total": t_enc + t_ver}


def _stats(x: np.ndarray) -> dict:
    return {"median_us": float(np.median(x)), "p99_us": float(np.percentile(x, 99))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks.can_secoc", description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=5000, help="command cycles per mode")
    ap.add_argument("--axles", type=int, default=4, help="axles (frames per cycle = axles + 1)")
    ap.add_argument("--out", type=Path, help="write can_secoc.json here")
    args = ap.parse_args(argv)
    if args.cycles < 1:
        ap.error("--cycles must be >= 1")
    result = {"cycles": args.cycles, "axles": args.axles, "frames_per_cycle": args.axles + 1}
    for mode in ("none", "secoc"):
        times = measure(mode, args.cycles, args.axles)
        result[mode] = {part: _stats(t) for part, t in times.items()}
        for part in ("encode", "verify", "total"):
            s = result[mode][part]
            print(f"can_secoc {mode:5s} {part:6s} per cycle: median {s['median_us']:8.1f} us, "
                  f"p99 {s['p99_us']:8.1f} us")
    ratio = result["secoc"]["total"]["median_us"] / result["none"]["total"]["median_us"]
    added = result["secoc"]["total"]["median_us"] - result["none"]["total"]["median_us"]
    result["secoc_over_none_median_ratio"] = ratio
    print(f"can_secoc secoc/none total median ratio {ratio:.2f} ({added:+.1f} us per "
          f"{PERIOD_S * 1e3:g} ms cycle)")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "can_secoc.json").write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
