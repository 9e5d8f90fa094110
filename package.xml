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
  <!-- launch/fine_alignment.launch.py (ros2 launch; not on PyPI, so absent in the venv) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>insalign_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- Message slot definitions, used to zero CDR padding when writing bags. -->
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <!-- publish_tf only; not on PyPI, so absent in the wheel-only venv (the node says so) -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- rosbag2 QoS profile YAML in bags. -->
  <exec_depend>python3-yaml</exec_depend>
  <!-- Plots of the demo, `insalign montecarlo`, `insalign plot` and `align` with a PNG. -->
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- Progress bars of `insalign characterize` and `insalign align BAG...`. -->
  <exec_depend>python3-tqdm</exec_depend>
  <!--
    Also needed, but not declared because rosdep has no key for them (no python3-mcap or
    python3-mcap-pip, no python3-zstandard, python3-lz4 or python3-rosbags key in
    ros/rosdistro rosdep/python.yaml as of its 2025 revisions; Debian 12 has no
    python3-mcap package either):
      zstandard (PyPI)  zstd chunk (de)compression of the MCAP bags (insalign_ros.bag)
      lz4       (PyPI)  lz4 chunks, when reading bags written by other tools
      mcap      (PyPI)  the reference MCAP library, an independent reader for tests
      rosbags   (PyPI)  an independent rosbag2 reader for tests
      allantools (PyPI) the Allan deviation of the noise identification
                        (insalign_ros.core.noise.allan, `insalign characterize`)
    Install them with pip, pinned in requirements/python.txt (`make setup` does). On a
    ROS 2 Jazzy install: pip install zstandard lz4 mcap rosbags allantools (without upgrading
    numpy).
    Declare them here once rosdep keys exist.
  -->

  <!-- The ROS 2 linters as tests (test/test_flake8.py, test_pep257.py, test_copyright.py). -->
  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
