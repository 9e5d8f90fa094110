<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>insalign_ros</name>
  <version>0.1.0</version>
  <description>
    Static fine alignment of a strapdown INS for ROS 2: a ROS-free core (strapdown INS,
    12-state error EKF with ZUPT and heading updates, IMU simulator, observability analysis),
    the fine_alignment and imu_sim nodes, and the insalign command line tool.
  </description>
  <maintainer email="maintainers@users.noreply.insalignros.example">insalign_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>insalign_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- Plots of the demo and of `insalign montecarlo`. -->
  <exec_depend>python3-matplotlib</exec_depend>
  <!--
    Also needed, but not declared because rosdep has no key for them (neither a
    python3-mcap key nor a python3-mcap-pip key in ros/rosdistro rosdep/python.yaml, and
    Debian 12 has no python3-mcap package):
      mcap     (PyPI)  MCAP bag writing/reading, with zstandard for chunk compression
      rosbags  (PyPI)  independent bag reader used by the tests
    Install them with pip: `pip install -r requirements/python.txt` (pinned), which
    `make setup` does. Declare them here once rosdep keys exist.
  -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
