<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>follower_perception</name>
  <version>0.1.0</version>
  <description>Ball detector node: HSV threshold, filters and HoughCircles on the camera stream (paper section 3.2).</description>
  <maintainer email="follower@example.com">follower developers</maintainer>
  <license>MIT</license>

  <exec_depend>follower_core</exec_depend>
  <exec_depend>follower_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
