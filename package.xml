<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>handgrasp_ros</name>
  <version>0.1.0</version>
  <description>
    Kinematics, contacts, grasp forces and cable tension of a body-powered,
    3D-printed prosthetic hand (e-NABLE Raptor style), as ROS 2 nodes.
  </description>
  <maintainer email="handgrasp@example.org">handgrasp_ros developers</maintainer>
  <!-- the code; the YCB meshes in data/ycb are CC BY 4.0 (data/ycb/LICENSE) -->
  <license file="LICENSE">Apache-2.0</license>
  <license file="data/ycb/LICENSE">CC-BY-4.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- ROS client library and every interface package the nodes import -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- `ros2 launch handgrasp_ros handgrasp.launch.xml` (launch/, installed to share/) -->
  <exec_depend>ros2launch</exec_depend>

  <!-- Python dependencies with rosdep keys (Debian/Ubuntu packages) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-lxml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <!--
    pip-only dependencies (no rosdep key, or none at the version the code needs):
    install them with `pip install -r requirements-ros.txt` (see README, "Real ROS 2 Jazzy"):
      pin (Pinocchio 4), coal, python-fcl, trimesh, osqp, clarabel, rerun-sdk,
      rosbags, mcap, mcap-ros2-support, pyarrow, tqdm, threadpoolctl; tests also yourdfpy
      (no deps) and pytest-xdist.
    rerun-sdk needs numpy >= 2, so that file also puts numpy, scipy and matplotlib (pip builds)
    into the venv, over the system's numpy 1 builds there only.
  -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>ament_index_python</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
