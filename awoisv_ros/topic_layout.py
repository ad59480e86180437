"""Field names of the reference_horizon message, shared by the nodes that write and read it
(nodes/conversions.py, nodes/qos.py) and the ROS-free bag reader (bag/reader.py); docs/ros.md.

reference_horizon (trajectory_msgs/JointTrajectory): joint_names = HORIZON_JOINTS, point k holds
their values at MPC stage k (s m, kappa 1/m, e_psi_ref rad, v_ref and v_cmd m/s, psi_path rad);
point 0's effort holds the measured Frenet state in FRENET_STATE_FIELDS order (MeasuredState's).
"""
from __future__ import annotations

from dataclasses import fields

from .control.types import MeasuredState

HORIZON_JOINTS = ("s", "kappa", "e_psi_ref", "v_ref", "v_cmd", "psi_path")
FRENET_STATE_FIELDS = tuple(f.name for f in fields(MeasuredState))
