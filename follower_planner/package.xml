<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>follower_planner</name>
  <version>0.1.0</version>
  <description>Planner node: the two MLPs of Tables 1 and 2 turn ball and sonar readings into /cmd_vel; teleop, recorder and training tools.</description>
  <maintainer email="follower@example.com">follower developers</maintainer>
  <license>MIT</license>

  <exec_depend>follower_core</exec_depend>
  <exec_depend>follower_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- ray (requirements.txt): imported only for the benchmark on a Ray cluster -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
