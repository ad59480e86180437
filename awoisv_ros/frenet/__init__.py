"""Reference paths in Frenet coordinates: construction, projection, horizon lookup, scenarios."""
from __future__ import annotations

from .angles import wrap_angle
from .horizon import ReferenceHorizon
from .path import DEFAULT_DS, DEFAULT_SEARCH_WINDOW, HORIZON_MIN_SPEED, ReferencePath
from .scenario import InitialState, Scenario, StopRule, available_scenarios, load_scenario, scenario_dirs
from .segments import Segment, SegmentSpan, parse_segment
from .speed import SpeedProfile

__all__ = [
    "DEFAULT_DS", "DEFAULT_SEARCH_WINDOW", "HORIZON_MIN_SPEED", "InitialState", "ReferenceHorizon",
    "ReferencePath", "Scenario", "Segment", "SegmentSpan", "SpeedProfile", "StopRule", "available_scenarios",
    "load_scenario", "parse_segment", "scenario_dirs", "wrap_angle",
]
