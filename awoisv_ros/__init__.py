"""awoisv_ros: path tracking for all-wheel omni-directional independent steering vehicles.

The numeric core (vehicle, kinematics, tire, dynamics, frenet, control, sim) imports without rclpy;
the ROS 2 nodes live in awoisv_ros.nodes.
"""
import os as _os

# The controllers work on matrices of size 5-500: BLAS worker threads only add latency on the 2-4
# core machines this runs on (measured: LTVMPC step 23 ms -> 2 ms median with one thread). Set
# before numpy is first imported by any entry point of the package; an explicit user value wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
