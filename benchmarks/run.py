"""Run every registered benchmark: `python -m benchmarks.run --out DIR` (what `make bench` calls).

Each entry of BENCHMARKS is a module with `main(argv) -> int` accepting `--out DIR`; all write
into the same DIR under their own file names. A module that is not present is reported as skipped.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
from pathlib import Path

# closed_loop_speed includes the controller timing of benchmarks.controller_bench (awoisv-bench).
BENCHMARKS = ("benchmarks.closed_loop_speed", "benchmarks.cold_cache", "benchmarks.horizon_lookup",
              "benchmarks.ros_latency", "benchmarks.can_secoc")


def _available(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # the parent package is missing
        return False


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks.run", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    args = parser.parse_args(argv)
    failed = []
    for module in BENCHMARKS:
        if not _available(module):
            print(f"{module}: skipped (module not found)")
            continue
        print(f"== {module}")
        code = importlib.import_module(module).main(["--out", str(args.out)])
        if code:
            failed.append(f"{module} (exit {code})")
    if failed:
        print("failed: " + ", ".join(failed))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
