"""Per-message fault decisions from a FaultSpec and a seeded RNG (pure: time is an argument).

Each topic or bus gets its own FaultInjector (`spec`, `stream` name); its RNG is seeded with
(fault_seed, stream), so one stream's decisions do not depend on the traffic of the others.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from .spec import FaultSpec


@dataclass(frozen=True)
class Decision:
    """What to do with one message: drop it, or publish it after `delay` s with the stamp
    moved by `stamp_offset` s."""

    drop: bool
    delay: float = 0.0
    stamp_offset: float = 0.0


DROP = Decision(True)


def corrupt_frame_data(data: bytes, bit: int) -> bytes:
    """`data` with bit number `bit` (0 = LSB of byte 0) flipped."""
    out = bytearray(data)
    out[bit // 8] ^= 1 << (bit % 8)
    return bytes(out)


class FaultInjector:
    """Seeded decisions of one message stream. `t` is the steady-clock time in s."""

    def __init__(self, spec: FaultSpec, stream: str = ""):
        self.spec = spec
        self.rng = np.random.default_rng([spec.fault_seed, zlib.crc32(stream.encode())])
        self.t0: float | None = None
        self.offset_count = 0
        self.counts = {"messages": 0, "dropped": 0, "delayed": 0, "stalled": 0, "stamp_offset": 0,
                       "frames": 0, "lost": 0, "corrupted": 0}

    def _active(self, t: float) -> bool:
        if self.t0 is None:
            self.t0 = t
        return t - self.t0 >= self.spec.fault_start

    def in_stall(self, t: float) -> bool:
        """True while a stall lasts (stalls start at fault_start + k * fault_stall_period)."""
        s = self.spec
        if not (s.fault_stall_period and s.fault_stall_duration) or self.t0 is None:
            return False
        phase = (t - self.t0 - s.fault_start) % s.fault_stall_period
        return t - self.t0 >= s.fault_start and phase >= s.fault_stall_period - s.fault_stall_duration

    def should_drop(self, t: float) -> bool:
        """Drop by the drop rate or because the publisher is stalled."""
        if self.in_stall(t):
            self.counts["stalled"] += 1
            return True
        return bool(self.spec.fault_drop_rate) and self.rng.random() < self.spec.fault_drop_rate

    def delay_for(self) -> float:
        """Added delay in s: fault_delay + U(0, fault_jitter)."""
        s = self.spec
        return s.fault_delay + (self.rng.uniform(0.0, s.fault_jitter) if s.fault_jitter else 0.0)

    def stamp_offset(self) -> float:
        """Stamp offset in s for the next message (fault_stamp_offset_count of them, or all)."""
        s = self.spec
        if not s.fault_stamp_offset:
            return 0.0
        if s.fault_stamp_offset_count and self.offset_count >= s.fault_stamp_offset_count:
            return 0.0
        self.offset_count += 1
        self.counts["stamp_offset"] += 1
        return s.fault_stamp_offset

    def decide(self, t: float) -> Decision:
        """The fate of one message published at steady time t (s)."""
        self.counts["messages"] += 1
        if not self._active(t):
            return Decision(False)
        if self.should_drop(t):
            self.counts["dropped"] += 1
            return DROP
        delay = self.delay_for()
        if delay:
            self.counts["delayed"] += 1
        return Decision(False, delay, self.stamp_offset())

    def corrupt(self, t: float, data: bytes) -> bytes | None:
        """The fate of one CAN frame sent at steady time t (s): None (lost) or its payload,
        with one random bit flipped at the corruption rate."""
        s = self.spec
        self.counts["frames"] += 1
        if not self._active(t):
            return data
        if s.can_fault_loss_rate and self.rng.random() < s.can_fault_loss_rate:
            self.counts["lost"] += 1
            return None
        if s.can_fault_corrupt_rate and data and self.rng.random() < s.can_fault_corrupt_rate:
            self.counts["corrupted"] += 1
            return corrupt_frame_data(data, int(self.rng.integers(0, 8 * len(data))))
        return data
