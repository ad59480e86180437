"""ROS 2 nodes of awoisv_ros (rclpy). Each node module has a `main` console entry point and a
node class that can also be composed with others in one process (awoisv_ros.nodes.compose).
Topics and QoS: awoisv_ros.nodes.qos; parameters: config/nodes.yaml and config/mpc.yaml."""
from .runtime import NODE_CLASSES, node_class

__all__ = ["NODE_CLASSES", "node_class"]
