<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>follower_drivers</name>
  <version>0.1.0</version>
  <description>Camera, ultrasonic, motor and encoder-odometry driver nodes, with simulated (mock) hardware backends.</description>
  <maintainer email="follower@example.com">follower developers</maintainer>
  <license>MIT</license>

  <exec_depend>follower_core</exec_depend>
  <exec_depend>follower_ros</exec_depend>
  <!-- backend gpio needs libgpiod's v2 Python bindings: apt python3-libgpiod, pip
       gpiod==2.5.0 (requirements.txt; docs/hardware.md); imported only when that backend
       starts -->
  <exec_depend>python3-libgpiod</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <!-- cv2: the camera backend and the top-down video; rosdep python3-opencv is the apt
       package of what pip installs as opencv-python-headless -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
