<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>phobos_elevator_ros</name>
  <version>0.1.0</version>
  <description>ROS 2 Jazzy simulation and telemetry stack for a space elevator anchored on Phobos below the Mars-Phobos L1 point.</description>
  <maintainer email="phobos-elevator@example.com">Phobos Elevator Team</maintainer>
  <license>Apache-2.0</license>
  <!-- no <url>: the project has no public repository or website address yet -->

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <!-- launch/elevator.launch.py (phobos_elevator_ros/nodes/launch_file.py) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- pip-only, no rosdep key (requirements.txt; dask's scheduler is `distributed`):
       mcap rosbags distributed -->

  <!-- test/: pytest with pytest-xdist (make test) and hypothesis; colcon for
       test_package_colcon_build; the ros2 CLI and ros2 launch for test_graph_ros2_tools;
       mcap-ros2-support (import mcap_ros2) has no rosdep key (requirements-dev.txt) -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>
  <test_depend>ament_package</test_depend>
  <test_depend>ros2cli</test_depend>
  <test_depend>ros2launch</test_depend>
  <test_depend>ros2node</test_depend>
  <test_depend>ros2param</test_depend>
  <test_depend>ros2pkg</test_depend>
  <test_depend>ros2service</test_depend>
  <test_depend>ros2topic</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
