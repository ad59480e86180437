"""A python-can bus wrapper that loses or corrupts the frames it sends (fault injection).

`FaultyBus(bus, injector)` forwards everything to `bus`; `send(msg)` asks the injector
(awoisv_ros.faults.FaultInjector, or anything with `corrupt(t, data) -> bytes | None`): None
drops the frame silently (as a lost frame on the wire), other bytes are sent in place of the
payload (one flipped bit: the receiver's checksum must catch it). Reception is untouched.
"""
from __future__ import annotations

import time

import can


class FaultyBus:
    """Wraps the bus that msg_bridge.open_bus returned."""

    def __init__(self, bus: can.BusABC, injector):
        self.bus, self.injector = bus, injector

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        data = self.injector.corrupt(time.monotonic(), bytes(msg.data))
        if data is None:
            return
        if data != bytes(msg.data):
            msg = can.Message(arbitration_id=msg.arbitration_id, data=data, dlc=msg.dlc,
                              is_extended_id=msg.is_extended_id, timestamp=msg.timestamp)
        self.bus.send(msg, timeout=timeout)

    def __getattr__(self, name):
        return getattr(self.bus, name)

    def __iter__(self):
        return iter(self.bus)
