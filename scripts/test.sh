#!/usr/bin/env bash
# Runs every test: gtest (catkin run_tests), then pytest. Fails on any failure.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
ws="$root/build/ws"
"$root/scripts/build.sh" all tests
# The install space as a user's `catkin_make install` makes it (test/python/test_install.py).
"$root/scripts/build.sh" install >/dev/null
[ -f "$root/build/test_frames.bag" ] || /usr/bin/python3 "$root/scripts/make_bag.py" --out "$root/build/test_frames.bag"
# The same frames on compressed / compressedDepth topics (test/rostest/compressed.test).
[ -f "$root/build/test_frames_compressed.bag" ] ||
  /usr/bin/python3 "$root/scripts/make_bag.py" --compressed --out "$root/build/test_frames_compressed.bag" >/dev/null
# The same frames with depth in a camera of its own (test/rostest/unregistered.test).
[ -f "$root/build/test_frames_unregistered.bag" ] ||
  /usr/bin/python3 "$root/scripts/make_bag.py" --unregistered --out "$root/build/test_frames_unregistered.bag" >/dev/null
# The lens covered for frames 130-149, then on at 170 (test/rostest/stress.test).
[ -f "$root/build/test_frames_covered.bag" ] ||
  /usr/bin/python3 "$root/scripts/make_bag.py" --cover 30,20,40 --out "$root/build/test_frames_covered.bag" >/dev/null
# There and back over the same frames, even ones out and odd ones back (test/rostest/loop_closure.test).
[ -f "$root/build/test_frames_loop.bag" ] ||
  /usr/bin/python3 "$root/scripts/make_bag.py" --round-trip --out "$root/build/test_frames_loop.bag" >/dev/null
cd "$ws"
set +u  # setup.bash reads unset variables
source devel/setup.bash
set -u
rm -rf build/test_results
catkin_make --source .src -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_INSTALL_PREFIX="$ws/.install" run_tests -j1 >"$root/build/run_tests.log" 2>&1 || true
grep -E "^\[( +OK|  FAILED|  PASSED|==========) " "$root/build/run_tests.log" | grep -vE "OK \]" || true
catkin_test_results build/test_results
cd "$root"
/usr/bin/python3 -m pytest -q test/python
