#!/usr/bin/env bash
# Runs every test: gtest (catkin run_tests), then pytest. Fails on any failure.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
ws="$root/build/ws"
"$root/scripts/build.sh" tests
cd "$ws"
rm -rf build/test_results
catkin_make -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 run_tests -j1
catkin_test_results build/test_results
source devel/setup.bash
cd "$root"
/usr/bin/python3 -m pytest -q test/python
