"""Print the README's per-node parameter tables from the nodes' declarations.

    python tools/param_tables.py            # markdown on stdout
    python tools/param_tables.py --check    # exit 1 if README.md differs (the test runs this)
"""
from __future__ import annotations

import argparse
import importlib
import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
NODES = ("path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge", "plant_simulator", "recorder")


def _value(v) -> str:
    if isinstance(v, (list, tuple)):
        items = [_value(x) for x in v[:3]]
        return "[" + ", ".join(items) + (", ...]" if len(v) > 3 else "]")
    if isinstance(v, str):
        return f'"{v}"' if not v else v
    if isinstance(v, float):
        return f"{v:g}"
    return str(v).lower() if isinstance(v, bool) else str(v)


FAULTS = "fault injection (every node)"


def table(node: str) -> str:
    if node == FAULTS:
        params = importlib.import_module("awoisv_ros.nodes.faults").FAULT_PARAMS
    else:
        params = importlib.import_module(f"awoisv_ros.nodes.{node}").PARAMS
    rows = ["| parameter | type | unit | default | meaning |", "| --- | --- | --- | --- | --- |"]
    for p in params:
        rows.append(f"| `{p.name}` | {p.type_name} | {p.unit} | `{_value(p.default)}` | "
                    f"{p.description.replace('|', chr(92) + '|')} |")
    return "\n".join(rows)


def render_into(text: str) -> str:
    """README text with each '#### <node>' section's table replaced by the generated one."""
    for node in (*NODES, FAULTS):
        pattern = re.compile(rf"(#### {re.escape(node)}\n(?:(?!\| parameter).*\n)*?)(\| parameter \|.*\n(?:\|.*\n)*)")
        if not pattern.search(text):
            raise ValueError(f"README.md: no parameter table under '#### {node}'")
        text = pattern.sub(lambda m, n=node: m.group(1) + table(n) + "\n", text, count=1)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with README.md instead of printing")
    ap.add_argument("--write", action="store_true", help="rewrite the tables in README.md")
    args = ap.parse_args(argv)
    current = README.read_text()
    updated = render_into(current)
    if args.check:
        if updated != current:
            print("README.md parameter tables are out of date: run python tools/param_tables.py --write",
                  file=sys.stderr)
            return 1
        return 0
    if args.write:
        README.write_text(updated)
        return 0
    print("\n\n".join(f"#### {n}\n\n{table(n)}" for n in (*NODES, FAULTS)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
