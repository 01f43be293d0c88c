#!/usr/bin/env bash
# depth_image_proc/point_cloud_xyzrgb against cmhanet_ros/PointCloudXyzrgbNodelet on
# the shipped bag. Debian ships depth_image_proc only as a shared library
# (libdepth-image-proc0d): no package.xml and no plugin description, so neither
# rosdep nor pluginlib can find it. A throw-away package in a temporary folder
# describes the library's nodelet for pluginlib, for this comparison only.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/../.." && pwd)
lib=/usr/lib/x86_64-linux-gnu/libdepth_image_proc.so.0d
[ -f "$lib" ] || { echo "needs libdepth-image-proc0d (apt-get install libdepth-image-proc0d)"; exit 2; }
bag="$root/build/test_frames.bag"
[ -f "$bag" ] || /usr/bin/python3 "$root/scripts/make_bag.py" --out "$bag"
shim=$(mktemp -d)
trap 'rm -rf "$shim"' EXIT
mkdir -p "$shim/lib" "$shim/src/depth_image_proc"
ln -s "$lib" "$shim/lib/libdepth_image_proc.so"
cat > "$shim/src/depth_image_proc/package.xml" << 'XML'
<?xml version="1.0"?>
<package format="2">
  <name>depth_image_proc</name>
  <version>1.17.0</version>
  <description>Debian's libdepth-image-proc0d described for pluginlib (comparison only)</description>
  <maintainer email="dev@cmhanet-ros.invalid">cmhanet_ros developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>nodelet</exec_depend>
  <export><nodelet plugin="${prefix}/plugins.xml"/></export>
</package>
XML
cat > "$shim/src/depth_image_proc/plugins.xml" << 'XML'
<library path="libdepth_image_proc">
  <class name="depth_image_proc/point_cloud_xyzrgb" type="depth_image_proc::PointCloudXyzrgbNodelet"
         base_class_type="nodelet::Nodelet"><description>point_cloud_xyzrgb</description></class>
</library>
XML
set +u
source "$root/build/ws/devel/setup.bash"
set -u
export ROS_PACKAGE_PATH="$shim/src:$ROS_PACKAGE_PATH" CMAKE_PREFIX_PATH="$shim:$CMAKE_PREFIX_PATH"
roslaunch "$root/bench/depth_image_proc/compare.launch" bag:="$bag" > "$shim/launch.log" 2>&1 &
launch=$!
/usr/bin/python3 "$root/bench/depth_image_proc/compare_clouds.py"
kill -INT "$launch" 2> /dev/null || true
wait "$launch" 2> /dev/null || true
