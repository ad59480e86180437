"""Scenario files (config/scenarios/*.yaml): reference path, speed profile, initial state, stop rule.

Scenario keys on top of the path keys of ReferencePath.from_mapping:
  name, description            text
  initial: {s, d, e_psi_deg, v}  initial Frenet state (m, m, deg, m/s); all optional, v defaults to
                               the reference speed at s
  stop: {at, time_factor}      at: end_of_path (default) or an arc length in m; the run also ends
                               after time_factor (default 1.5) x the nominal travel time
  speed_sweep, controllers     lists the paper's experiment uses (metadata for the callers)
  extends                      inherit another scenario file's keys (see yaml_io)
Names resolve in config/scenarios where resources.py finds it: the ament share directory of a
colcon install, the package data of a pip install, the source tree.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from .. import resources
from ..config_check import ConfigError
from .path import ReferencePath
from .profiles import finite_number
from .speed import SpeedProfile
from .yaml_io import read_mapping

DEFAULT_TIME_FACTOR = 1.5
_INITIAL_KEYS = {"s", "d", "e_psi_deg", "v"}
_STOP_KEYS = {"at", "time_factor"}


@dataclass(frozen=True)
class StopRule:
    """End of a run: the arc length s (m) reaches stop_s, or the time since the run's first state
    (s; the plant's t in the closed loop, since the first odometry stamp in the ROS graph) reaches
    max_time. One rule for the offline loop and the path_preprocessor node."""

    stop_s: float = math.inf
    max_time: float = math.inf

    def within(self, duration: float | None) -> "StopRule":
        """The rule with the run also ending `duration` s after its start (None or <= 0: unchanged)."""
        if duration is None or duration <= 0:
            return self
        return StopRule(self.stop_s, min(self.max_time, float(duration)))

    def finished(self, s: float, t: float) -> bool:
        return s >= self.stop_s or t >= self.max_time


@dataclass(frozen=True)
class InitialState:
    """Initial Frenet state: s, d in m, e_psi in rad, v in m/s."""

    s: float = 0.0
    d: float = 0.0
    e_psi: float = 0.0
    v: float = 0.0


@dataclass(frozen=True, eq=False)
class Scenario:
    """A loaded scenario; `speed` is the peak target speed in m/s after any override."""

    name: str
    description: str
    path: ReferencePath
    speed_profile: SpeedProfile
    initial: InitialState
    stop_s: float             # m, the run ends when s reaches this
    max_time: float           # s, or when this much time has passed
    speed: float
    speed_sweep: tuple[float, ...]
    controllers: tuple[str, ...]
    source: Path

    @property
    def nominal_duration(self) -> float:
        """Travel time in s from the initial s to stop_s along the speed profile (creep-floored)."""
        return self.speed_profile.duration(min(self.initial.s, self.stop_s), self.stop_s)

    def initial_pose(self) -> tuple[float, float, float]:
        """Global (x m, y m, psi rad) of the initial state."""
        x, y = self.path.cartesian(self.initial.s, self.initial.d)
        return float(x), float(y), self.path.heading(self.initial.s) + self.initial.e_psi

    def stop_rule(self, duration: float | None = None) -> StopRule:
        """The scenario's stop rule, optionally also ending the run after `duration` s."""
        return StopRule(self.stop_s, self.max_time).within(duration)

    def finished(self, s: float, t: float) -> bool:
        """Stop rule: arc length s (m) reached stop_s, or time t (s) reached max_time."""
        return self.stop_rule().finished(s, t)


def scenario_dirs() -> list[Path]:
    """Existing directories searched for scenario names, in order (see resources.py)."""
    return resources.scenario_dirs()


def available_scenarios() -> list[str]:
    """Scenario names found in scenario_dirs()."""
    return sorted({p.stem for d in scenario_dirs() for p in d.glob("*.yaml")})


def resolve_scenario(name_or_path: str | Path) -> Path:
    """File of a scenario name ('case1') or an existing path."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".yaml" or candidate.is_file():
        if not candidate.is_file():
            raise ValueError(f"scenario file {candidate} does not exist")
        return candidate
    for d in scenario_dirs():
        if (d / f"{name_or_path}.yaml").is_file():
            return d / f"{name_or_path}.yaml"
    raise ValueError(f"unknown scenario {name_or_path!r}; searched {[str(d) for d in scenario_dirs()]}, "
                     f"available: {available_scenarios()}")


def load_scenario(name_or_path: str | Path, speed: float | None = None) -> Scenario:
    """Load a scenario by name or path; `speed` (m/s) rescales every target speed so the peak equals
    it (for a constant-speed scenario such as case1 this replaces the speed)."""
    source = resolve_scenario(name_or_path)
    data = read_mapping(source)
    try:
        path = ReferencePath.from_mapping(data, peak_speed=speed)
        if path.speed_profile is None:
            raise ValueError("needs a target speed ('speed' or per-segment 'v_ref')")
        initial = _initial(data.get("initial") or {}, path)
        stop = data.get("stop") or {}
        if not isinstance(stop, dict) or set(stop) - _STOP_KEYS:
            raise ValueError(f"stop: must be a mapping with keys {sorted(_STOP_KEYS)}, got {stop!r}")
        at = stop.get("at", "end_of_path")
        stop_s = path.length if at == "end_of_path" else finite_number(at, "stop.at", non_negative=True)
        if stop_s > path.length:
            raise ValueError(f"stop.at: {stop_s} m lies beyond the path end ({path.length:.3f} m)")
        factor = finite_number(stop.get("time_factor", DEFAULT_TIME_FACTOR), "stop.time_factor", positive=True)
        nominal = path.speed_profile.duration(min(initial.s, stop_s), stop_s)
        if not math.isfinite(nominal):
            raise ValueError("the speed profile never reaches stop.at (zero speed and no v_creep)")
        return Scenario(
            name=str(data.get("name", source.stem)), description=str(data.get("description", "")).strip(),
            path=path, speed_profile=path.speed_profile, initial=initial, stop_s=stop_s, max_time=factor * nominal,
            speed=path.speed_profile.peak,
            speed_sweep=tuple(finite_number(v, "speed_sweep", positive=True) for v in data.get("speed_sweep") or ()),
            controllers=tuple(str(c) for c in data.get("controllers") or ()), source=source)
    except ConfigError as exc:
        raise exc.in_file(source) from None
    except ValueError as exc:   # the path and profile checks name the key in their message
        raise ConfigError(source, None, str(exc)) from None


def _initial(spec: object, path: ReferencePath) -> InitialState:
    if not isinstance(spec, dict) or set(spec) - _INITIAL_KEYS:
        raise ValueError(f"initial: must be a mapping with keys {sorted(_INITIAL_KEYS)}, got {spec!r}")
    s = finite_number(spec.get("s", 0.0), "initial.s", non_negative=True)
    if s > path.length:
        raise ValueError(f"initial.s: {s} m lies beyond the path end ({path.length:.3f} m)")
    e_psi = math.radians(finite_number(spec.get("e_psi_deg", 0.0), "initial.e_psi_deg"))
    v = spec.get("v")
    v = path.v_ref_at(s) if v is None else finite_number(v, "initial.v", non_negative=True)
    return InitialState(s, finite_number(spec.get("d", 0.0), "initial.d"), e_psi, v)
