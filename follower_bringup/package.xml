<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>follower_bringup</name>
  <version>0.1.0</version>
  <description>Launcher scripts and shared robot description for the follower graph.</description>
  <maintainer email="follower@example.com">follower developers</maintainer>
  <license>MIT</license>

  <!-- the launchers start these packages' executables (no Python import of them) -->
  <exec_depend>follower_perception</exec_depend>
  <exec_depend>follower_planner</exec_depend>
  <exec_depend>follower_control</exec_depend>
  <exec_depend>follower_drivers</exec_depend>
  <exec_depend>follower_core</exec_depend>
  <exec_depend>follower_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- From PyPI (pinned in requirements.txt; no rosdep keys): record/play/bag_snapshot write
       and read bags with rosbags, foxglove_bridge serves Foxglove with foxglove-sdk:
       pip install rosbags foxglove-sdk -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
