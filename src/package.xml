<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>follower_core</name>
  <version>0.1.0</version>
  <description>ROS-free library of the follower: ball detection, kinematics, odometry, PI control, planner networks, simulated world.</description>
  <maintainer email="follower@example.com">follower developers</maintainer>
  <license>MIT</license>

  <!-- rosdep keys, not pip names: setup.py's install_requires says opencv-python-headless
       and pyyaml (PyPI), which rosdep/apt know as python3-opencv and python3-yaml. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- training, reports and plots (follower_core.learning, training_report, ...) -->
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
