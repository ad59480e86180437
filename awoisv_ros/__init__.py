"""awoisv_ros: path tracking for all-wheel omni-directional independent steering vehicles.

The numeric core (vehicle, kinematics, tire, dynamics, frenet, control, sim) imports without rclpy;
the ROS 2 nodes live in awoisv_ros.nodes.
"""
