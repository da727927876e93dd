<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>formation_control</name>
  <version>0.2.0</version>
  <description>Distributed multi-robot formation control with stream-based collision avoidance from lidar (DDPG policies, ONNX Runtime deployment).</description>
  <maintainer email="dev@formation-control.local">formation_control developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS: the nodes, the launch file and the package's data lookup -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- /tf: no wheel; interfaces/install.sh builds it into the venv, ROS installs have it -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Python: what setup.py installs (install_requires and the 'ros' extra); keys ending in
       -pip have no Debian package. Training (torch, onnx, gymnasium, pettingzoo) is not a run
       dependency: pip install '.[train]' -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-llvmlite</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-onnxruntime-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- the training tests; pettingzoo has no rosdep key: pip install '.[train]' -->
  <test_depend>python3-torch</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
