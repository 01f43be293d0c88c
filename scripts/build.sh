#!/usr/bin/env bash
# Builds the package in a catkin workspace under build/ (Release, Debian's python3).
# The full catkin log goes to build/build.log; it is shown only when the build fails.
set -euo pipefail
export PATH=/usr/bin:$PATH  # the pyenv python3 shim breaks catkin
root=$(cd "$(dirname "$0")/.." && pwd)
ws="$root/build/ws"
# The source space is hidden (.src): the workspace lives inside the package it
# builds, and roslib's resource search skips dot-directories, so it never walks
# back into the package through the symlink.
mkdir -p "$ws/.src"
# catkin caches the test environment at the first configure and only lists
# folders that exist then: make the devel python folder exist, or rostest
# cannot import this package's messages on a fresh clone.
mkdir -p "$ws/devel/lib/python3/dist-packages"
touch "$root/build/CATKIN_IGNORE"
[ -L "$ws/.src/cmhanet_ros" ] || ln -sfn "$root" "$ws/.src/cmhanet_ros"
cd "$ws"
echo "build: catkin_make $* (log: build/build.log)"
# The install space (`build.sh install`) is hidden too (.install), for the same reason:
# roslaunch would find every launch file twice.
if ! catkin_make --source .src -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_INSTALL_PREFIX="$ws/.install" -j"$(nproc)" "$@" \
  >"$root/build/build.log" 2>&1; then
  grep -E "error|Error" -A3 "$root/build/build.log" | head -60 || tail -60 "$root/build/build.log"
  echo "build failed: see build/build.log" >&2
  exit 1
fi
