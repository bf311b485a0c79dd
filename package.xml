<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_traj_planner</name>
  <version>0.1.0</version>
  <description>
    Smooth, vibration-free, time-bounded trajectories for a 4-axis (X, Y, Z, Q) gantry arm:
    jerk-limited joint and Cartesian (line, arc) moves whose S-curve parameters are tuned by
    RTPPSO (Wu et al., Appl. Sci. 2024, 14, 8234), PSO or GA, with a PyBullet simulated arm.
  </description>
  <maintainer email="dev@example.com">arm_traj_planner developers</maintainer>
  <license>Apache-2.0</license>

  <!-- What the code imports (test/test_package_xml.py keeps this list and the imports equal). -->
  <depend>rclpy</depend>
  <depend>arm_traj_interfaces</depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>rcl_interfaces</depend>
  <depend>rosgraph_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- launch/bringup.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pybullet</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
