"""FaultSpec: the fault-injection settings of one node, parsed and checked from parameters.

Units: rates are probabilities in [0, 1] per message or frame; times in s (delay, jitter and
stalls on the steady clock of the publishing process, stamp offsets added to header.stamp).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

ALL_TOPICS = "*"
UNFAULTED_TOPICS = frozenset({"/diagnostics"})   # the health channel stays intact under "*"


@dataclass(frozen=True)
class FaultField:
    """One fault parameter: name (the ROS parameter), default (fixes the type), unit, meaning."""

    name: str
    default: Any
    unit: str
    description: str


FAULT_FIELDS = (
    FaultField("fault_seed", 0, "-", "seed of the fault RNG (same seed, same faults)"),
    FaultField("fault_topics", (ALL_TOPICS,), "-",
               "topics of this node the topic faults apply to (* = all but /diagnostics)"),
    FaultField("fault_start", 0.0, "s", "topic and CAN faults begin this long after the first "
               "message or frame (steady clock)"),
    FaultField("fault_drop_rate", 0.0, "-", "probability that a published message is dropped"),
    FaultField("fault_delay", 0.0, "s", "added delay of every published message (steady clock)"),
    FaultField("fault_jitter", 0.0, "s", "extra delay drawn uniformly from [0, fault_jitter]"),
    FaultField("fault_stall_period", 0.0, "s", "every this long the publisher stalls (0 = never)"),
    FaultField("fault_stall_duration", 0.0, "s", "length of a stall: nothing is published meanwhile"),
    FaultField("fault_stamp_offset", 0.0, "s", "added to header.stamp of the faulted messages "
               "(> 0: from the future, < 0: from the past)"),
    FaultField("fault_stamp_offset_count", 0, "messages",
               "messages per topic that get the stamp offset (0 = every message)"),
    FaultField("can_fault_loss_rate", 0.0, "-", "probability that a CAN frame this node sends is lost"),
    FaultField("can_fault_corrupt_rate", 0.0, "-",
               "probability that a CAN frame this node sends has one payload bit flipped"),
)

_RATES = ("fault_drop_rate", "can_fault_loss_rate", "can_fault_corrupt_rate")
_NON_NEGATIVE = ("fault_start", "fault_delay", "fault_jitter", "fault_stall_period",
                 "fault_stall_duration", "fault_stamp_offset_count")


@dataclass(frozen=True)
class FaultSpec:
    """Fault settings; see FAULT_FIELDS for the meaning and unit of each."""

    fault_seed: int = 0
    fault_topics: tuple = (ALL_TOPICS,)
    fault_start: float = 0.0
    fault_drop_rate: float = 0.0
    fault_delay: float = 0.0
    fault_jitter: float = 0.0
    fault_stall_period: float = 0.0
    fault_stall_duration: float = 0.0
    fault_stamp_offset: float = 0.0
    fault_stamp_offset_count: int = 0
    can_fault_loss_rate: float = 0.0
    can_fault_corrupt_rate: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "fault_topics", tuple(self.fault_topics))
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"parameter {f.name} = {value!r}: must be finite")
        for name in _RATES:
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"parameter {name} = {getattr(self, name)!r}: a probability in [0, 1]")
        for name in _NON_NEGATIVE:
            if getattr(self, name) < 0:
                raise ValueError(f"parameter {name} = {getattr(self, name)!r}: must be >= 0")
        if self.fault_stall_period and self.fault_stall_duration >= self.fault_stall_period:
            raise ValueError(f"parameter fault_stall_duration = {self.fault_stall_duration!r}: "
                             f"must be below fault_stall_period = {self.fault_stall_period!r}")
        if any(not isinstance(t, str) or not t for t in self.fault_topics):
            raise ValueError(f"parameter fault_topics = {list(self.fault_topics)!r}: topic names or '*'")

    @classmethod
    def from_params(cls, values: Mapping[str, Any]) -> "FaultSpec":
        """From a parameter dict (missing keys: defaults; unknown keys are ignored by design,
        the node's own table holds its other parameters)."""
        kw = {}
        for f in FAULT_FIELDS:
            if f.name in values:
                value = values[f.name]
                if isinstance(f.default, float) and isinstance(value, int) and not isinstance(value, bool):
                    value = float(value)
                if type(f.default) is not type(value) and not isinstance(f.default, tuple):
                    raise ValueError(f"parameter {f.name} = {value!r}: expected {type(f.default).__name__}")
                kw[f.name] = value
        return cls(**kw)

    @property
    def topic_faults(self) -> bool:
        """True when any topic fault is set."""
        return bool(self.fault_drop_rate or self.fault_delay or self.fault_jitter
                    or (self.fault_stall_period and self.fault_stall_duration) or self.fault_stamp_offset)

    @property
    def can_faults(self) -> bool:
        return bool(self.can_fault_loss_rate or self.can_fault_corrupt_rate)

    @property
    def enabled(self) -> bool:
        return self.topic_faults or self.can_faults

    def applies_to(self, topic: str) -> bool:
        """True when the topic faults are set and cover `topic`."""
        if not self.topic_faults:
            return False
        if topic in self.fault_topics:
            return True
        return ALL_TOPICS in self.fault_topics and topic not in UNFAULTED_TOPICS
