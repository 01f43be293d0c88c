#!/usr/bin/env bash
# Installs every Debian package the project needs. Idempotent, non-interactive.
set -euo pipefail
PACKAGES=(
  build-essential cmake git
  catkin ros-core-dev libroscpp-dev ros-message-generation ros-message-runtime
  ros-std-msgs ros-geometry-msgs ros-sensor-msgs ros-nav-msgs ros-visualization-msgs ros-std-srvs
  libeigen3-dev libopencv-dev libpcl-dev libnanoflann-dev nlohmann-json3-dev libceres-dev
  libopenblas0-pthread
  libnodeletlib-dev libnodeletlib-tools pluginlib-dev libtf2-ros-dev libtf2-eigen-dev libcv-bridge-dev
  libmessage-filters-dev libimage-transport-dev libpcl-conversions-dev libdiagnostic-updater-dev ros-tf2-msgs
  librosbag-dev python3-rosbag python3-roslaunch python3-rostest rosbash python3-rosnode python3-rosservice
  python3-rostopic python3-tf2-ros python3-tf2-msgs python3-sensor-msgs python3-nav-msgs python3-geometry-msgs
  python3-std-srvs python3-visualization-msgs python3-diagnostic-msgs python3-pil python3-matplotlib
  python3-torch libtorch-dev pybind11-dev python3-dev python3-yaml python3-tqdm
  libgtest-dev googletest python3-pytest python3-numpy python3-open3d catkin-lint
  rviz xvfb imagemagick libgl1-mesa-dri  # RViz, and make demo's screenshot of it on a virtual display
)
# `setup.sh fuzz`: what `make fuzz` needs beside (clang with libFuzzer and the sanitizer runtimes).
[ "${1:-}" = "fuzz" ] && PACKAGES+=(clang libclang-rt-14-dev)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}"
$SUDO apt-get update
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
