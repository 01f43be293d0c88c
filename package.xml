<?xml version="1.0"?>
<package format="3">
  <name>cmhanet_ros</name>
  <version>0.1.0</version>
  <description>
    Live RGB-D registration for ROS 1: a ROS-free core (depth to points, KPConv
    pyramid, FPFH front end, SVD / RANSAC / LGR estimators, point-to-plane ICP,
    metrics), command-line tools and benchmarks; the CMHANet network and the
    nodelet build on it.
  </description>
  <maintainer email="dev@cmhanet-ros.invalid">cmhanet_ros developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>message_filters</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>cv_bridge</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>std_srvs</depend>
  <depend>diagnostic_updater</depend>
  <depend>pcl_conversions</depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rospy</exec_depend>  <!-- replay_report.py, play_when_subscribed.py, static_transform.py -->
  <exec_depend>python3-numpy</exec_depend>  <!-- replay_report.py, trajectory.py -->
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>libpcl-all-dev</depend>
  <depend>libnanoflann-dev</depend>
  <depend>libceres-dev</depend>
  <build_depend>nlohmann-json-dev</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <!-- Every system key here is a rosdep key of ros/rosdistro (rosdep/base.yaml and
       python.yaml; test/python/test_packaging.py holds the list it was checked
       against). libtorch (Debian libtorch-dev), libopenblas0-pthread (without it
       libtorch's matrix work is about 7x slower), python3-torch (training, the
       model's tests) and python3-open3d (the peer baselines) have no rosdep key:
       `make setup` (scripts/setup.sh) installs them with apt. Training, plotting
       (python3-matplotlib, for replay_report.py png:=), RViz and its screenshot
       (rviz, xvfb, imagemagick) are tools of the developer or optional: not run
       dependencies of the robot package. -->

  <test_depend>rostest</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>python3-tqdm</test_depend>
  <test_depend>python3-matplotlib</test_depend>
  <test_depend>python3-pil</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-numpy</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
