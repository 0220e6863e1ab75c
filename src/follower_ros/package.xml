<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>follower_ros</name>
  <version>0.1.0</version>
  <description>rclpy helpers shared by the follower nodes: parameters declared from follower_core tables and kept live, the one main() runner, QoS profiles, the final stop command, quaternions.</description>
  <maintainer email="follower@example.com">follower developers</maintainer>
  <license>MIT</license>

  <exec_depend>follower_core</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
