#!/usr/bin/env bash
# `make sanitize`: the gtests built with AddressSanitizer + UndefinedBehaviorSanitizer
# in their own workspace (build/sanitize), then run; any report fails.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
ws="$root/build/sanitize"
mkdir -p "$ws/.src" "$ws/devel/lib/python3/dist-packages"
touch "$root/build/CATKIN_IGNORE"
[ -L "$ws/.src/cmhanet_ros" ] || ln -sfn "$root" "$ws/.src/cmhanet_ros"
# Eigen turns its glibc-malloc shortcut off under ASan and would free with its own
# scheme what Debian's (unsanitized) PCL allocated with plain malloc: keep the shortcut.
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
tests=(test_core test_ros_layer test_model_output)
cd "$ws"
echo "sanitize: building ${tests[*]} (log: build/sanitize/build.log)"
catkin_make --source .src -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" -j"$(nproc)" "${tests[@]}" >build.log 2>&1 ||
  { grep -E "error" -A3 build.log | head -40; exit 1; }
# Leaks are not checked: ROS and libtorch keep process-lifetime singletons.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
for t in "${tests[@]}"; do
  echo "sanitize: $t"
  "$ws/devel/lib/cmhanet_ros/$t" --gtest_brief=1 >"$ws/$t.log" 2>&1 || { tail -40 "$ws/$t.log"; exit 1; }
  grep -E "PASSED|FAILED" "$ws/$t.log"
done
