"""Reading path / scenario YAML files, with single inheritance through `extends`.

`extends: other` (a name resolved next to the file, `.yaml` optional, or a relative path) loads the
other file first; the keys of this file then replace the inherited ones (shallow, key by key).
"""
from __future__ import annotations

from pathlib import Path

from ..config_check import ConfigError, read_yaml

PATH_KEYS = frozenset({"segments", "ds", "start", "closed", "speed", "speed_profile"})
SCENARIO_KEYS = frozenset({"name", "description", "initial", "stop", "speed_sweep", "controllers", "extends"})


def read_mapping(path: str | Path, _chain: tuple = ()) -> dict:
    """Top-level mapping of a YAML file with `extends` resolved; ValueError on any problem."""
    path = Path(path).resolve()
    if path in _chain:
        raise ValueError(f"extends: cycle {' -> '.join(p.name for p in _chain + (path,))}")
    data = read_yaml(path, "path/scenario")
    if not isinstance(data, dict):
        raise ConfigError(path, None, f"top level must be a mapping, got {type(data).__name__}")
    unknown = sorted(set(map(str, data)) - PATH_KEYS - SCENARIO_KEYS)
    if unknown:
        raise ConfigError(path, None, f"unknown key(s) {unknown}; allowed {sorted(PATH_KEYS | SCENARIO_KEYS)}")
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str) or not parent:
        raise ValueError(f"{path}: extends must be a file name, got {parent!r}")
    parent_path = path.parent / parent
    if parent_path.suffix != ".yaml":
        parent_path = parent_path.with_name(parent_path.name + ".yaml")
    merged = read_mapping(parent_path, _chain + (path,))
    merged.update(data)
    return merged
