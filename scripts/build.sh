#!/usr/bin/env bash
# Builds the package in a catkin workspace under build/ (Release, Debian's python3).
set -euo pipefail
export PATH=/usr/bin:$PATH  # the pyenv python3 shim breaks catkin
root=$(cd "$(dirname "$0")/.." && pwd)
ws="$root/build/ws"
mkdir -p "$ws/src"
touch "$root/build/CATKIN_IGNORE"
[ -L "$ws/src/cmhanet_ros" ] || ln -sfn "$root" "$ws/src/cmhanet_ros"
cd "$ws"
catkin_make -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 -j"$(nproc)" "$@"
