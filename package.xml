<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>awoisv_ros</name>
  <version>0.1.0</version>
  <description>Path tracking for all-wheel omni-directional independent steering vehicles (AWOISV):
    theta_R-beta_R kinematics, a generalized v-beta-r dynamic model, filtered tube-based LTV-MPC,
    a CAN bridge and a truth-plant simulator as rclpy nodes.</description>
  <maintainer email="maintainers@awoisv-ros.org">awoisv_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages the code imports (awoisv_ros/, msg_bridge/, launch/) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- Python dependencies with a rosdep key; the others (osqp, filterpy, casadi, cantools,
       crccheck, rosbags) come from `pip install -r requirements.txt`, see README -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>python3-msgpack</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
