"""The nodes' parameter tables (awoisv_ros/nodes/*.PARAMS, the one schema: name, type, default,
unit, range, description) rendered as the README's per-node tables and as config/nodes.yaml.

    python tools/param_tables.py            # the README tables (markdown) on stdout
    python tools/param_tables.py --check    # exit 1 if README.md or config/nodes.yaml differ (the test runs this)
    python tools/param_tables.py --write    # rewrite both from the declarations
"""
from __future__ import annotations

import argparse
import importlib
import json
import re
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
NODES_YAML = ROOT / "config" / "nodes.yaml"
NODES = ("path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge", "plant_simulator", "recorder")
FAULTS = "fault injection (every node)"
PLAIN = re.compile(r"^[A-Za-z0-9_/.=+-][A-Za-z0-9_/.=+ -]*$")   # strings written without quotes
COMMENT_COLUMN = 45
LINE = 120
NODES_YAML_HEADER = """\
# ROS 2 parameters of every awoisv_ros node (load with --ros-args --params-file config/nodes.yaml).
# Generated from the nodes' declarations by `python tools/param_tables.py --write`: edit the PARAMS
# tables in awoisv_ros/nodes/, not this file (the test suite checks that the two agree).
# The controller parameters of mpc_solver are in config/mpc.yaml (shared with the ROS-free core).
# Units in brackets; every parameter is declared with this type and default in the node's PARAMS table.
# Fault injection (every node; all off): awoisv_ros/faults, docs/ros.md "Fault injection". Set these
# per node (e.g. plant_simulator: fault_delay: 0.2 delays /odom) to test the chain's safety rules.
"""


def params_of(node: str, in_nodes_yaml: bool = False):
    """The node's table; for config/nodes.yaml mpc_solver's own parameters only (the controller's
    are in config/mpc.yaml)."""
    if node == FAULTS:
        return importlib.import_module("awoisv_ros.nodes.faults").FAULT_PARAMS
    module = importlib.import_module(f"awoisv_ros.nodes.{node}")
    return getattr(module, "NODE_PARAMS") if in_nodes_yaml and hasattr(module, "NODE_PARAMS") else module.PARAMS


def _value(v) -> str:
    if isinstance(v, (list, tuple)):
        items = [_value(x) for x in v[:3]]
        return "[" + ", ".join(items) + (", ...]" if len(v) > 3 else "]")
    if isinstance(v, str):
        return f'"{v}"' if not v else v
    if isinstance(v, float):
        return f"{v:g}"
    return str(v).lower() if isinstance(v, bool) else str(v)


def _range(p) -> str:
    if p.limit is not None:
        return p.limit.text()
    return p.rule or "-"


def table(node: str) -> str:
    rows = ["| parameter | type | unit | default | range | meaning |", "| --- | --- | --- | --- | --- | --- |"]
    for p in params_of(node):
        rows.append(f"| `{p.name}` | {p.type_name} | {p.unit} | `{_value(p.default)}` | "
                    f"{_range(p).replace('|', chr(92) + '|')} | {p.description.replace('|', chr(92) + '|')} |")
    return "\n".join(rows)


def render_into(text: str) -> str:
    """README text with each '#### <node>' section's table replaced by the generated one."""
    for node in (*NODES, FAULTS):
        pattern = re.compile(rf"(#### {re.escape(node)}\n(?:(?!\| parameter).*\n)*?)(\| parameter \|.*\n(?:\|.*\n)*)")
        if not pattern.search(text):
            raise ValueError(f"README.md: no parameter table under '#### {node}'")
        text = pattern.sub(lambda m, n=node: m.group(1) + table(n) + "\n", text, count=1)
    return text


def _yaml_value(v, indent: int) -> str:
    """Flow-style YAML of a default; lists wrap at LINE columns, continued under the first item."""
    if isinstance(v, (list, tuple)):
        items = [_yaml_value(x, 0) for x in v]
        lines, line = [], "["
        for i, item in enumerate(items):
            piece = item + (", " if i < len(items) - 1 else "]")
            if len(line) + len(piece) + indent > LINE and line != "[":
                lines.append(line.rstrip())
                line = " " * (indent + 1)
            line += piece
        return "\n".join([*lines, line])
    if isinstance(v, str):
        return v if PLAIN.match(v) and yaml.safe_load(v) == v else json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def nodes_yaml() -> str:
    """config/nodes.yaml from the declarations: /** (the fault parameters), then every node."""
    out = [NODES_YAML_HEADER.rstrip("\n")]
    for section, node in (("/**", FAULTS), *((n, n) for n in NODES)):
        out += [f"{section}:", "  ros__parameters:"]
        for p in params_of(node, in_nodes_yaml=True):
            key = f"    {p.name}: "
            value = _yaml_value(p.default, len(key))
            comment = f"# [{p.unit}] {p.description}"
            first = value.splitlines()[0]
            if "\n" not in value and len(key + first) < COMMENT_COLUMN - 1 and \
                    COMMENT_COLUMN + len(comment) <= 160:
                out.append(f"{key}{value}".ljust(COMMENT_COLUMN) + comment)
            else:
                out += [f"    {comment}", key + value]
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with README.md and config/nodes.yaml")
    ap.add_argument("--write", action="store_true", help="rewrite the README tables and config/nodes.yaml")
    args = ap.parse_args(argv)
    current = README.read_text()
    updated = render_into(current)
    generated = nodes_yaml()
    if yaml.safe_load(generated) is None:
        raise ValueError("generated nodes.yaml does not parse")
    if args.check:
        stale = [str(f.relative_to(ROOT)) for f, new in ((README, updated), (NODES_YAML, generated))
                 if f.read_text() != new]
        if stale:
            print(f"{', '.join(stale)} out of date with the nodes' declarations: run python "
                  "tools/param_tables.py --write", file=sys.stderr)
            return 1
        return 0
    if args.write:
        README.write_text(updated)
        NODES_YAML.write_text(generated)
        return 0
    print("\n\n".join(f"#### {n}\n\n{table(n)}" for n in (*NODES, FAULTS)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
