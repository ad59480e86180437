"""Fault injection (ROS-free core): a FaultSpec from parameters and seeded, pure decisions.

`FaultSpec` holds what to inject (topic faults: drop rate, delay + jitter, stalls, stamp offset;
CAN faults: frame loss and corruption); `FaultInjector` makes the per-message decisions from a
seeded RNG (same seed, same decisions). The thin ROS wrapper is awoisv_ros/nodes/faults.py, the
python-can bus wrapper msg_bridge/faulty_bus.py. Everything is off by default: a FaultSpec with
no fault set reports `enabled == False` and the wrappers are then not installed at all.
"""
from .injector import Decision, FaultInjector, corrupt_frame_data
from .spec import FAULT_FIELDS, FaultField, FaultSpec

__all__ = ["FAULT_FIELDS", "FaultField", "FaultSpec", "FaultInjector", "Decision", "corrupt_frame_data"]
