#!/usr/bin/env bash
# `make sanitize`: the gtests built with AddressSanitizer + UndefinedBehaviorSanitizer
# in their own workspace (build/sanitize), then run; any report fails.
# `make tsan` (scripts/sanitize.sh thread): the node, the nodelets and the ROS-layer
# gtests built with ThreadSanitizer (build/tsan); the gtests and the concurrency
# rostest (services from three threads while the worker tracks a looping bag) run
# against that build; any ThreadSanitizer report fails.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
mode=${1:-address}
# Eigen turns its glibc-malloc shortcut off under ASan and would free with its own
# scheme what Debian's (unsanitized) PCL allocated with plain malloc: keep the shortcut.
common="-fno-omit-frame-pointer -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
case "$mode" in
  address)
    ws="$root/build/sanitize"
    sanitizers="address,undefined"
    flags="-fsanitize=$sanitizers -fno-sanitize-recover=undefined $common"
    tests=(test_core test_ros_layer test_model_output)
    targets=("${tests[@]}")
    # Leaks are not checked: ROS and libtorch keep process-lifetime singletons.
    export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    ;;
  thread)
    ws="$root/build/tsan"
    sanitizers="thread"
    flags="-fsanitize=thread $common"
    tests=(test_ros_layer)
    targets=(test_ros_layer cmhanet_nodelets registration_node cmhanet_ros_generate_messages_py)
    export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1"
    ;;
  *)
    echo "usage: scripts/sanitize.sh [address|thread]" >&2
    exit 2
    ;;
esac
mkdir -p "$ws/.src" "$ws/devel/lib/python3/dist-packages"
touch "$root/build/CATKIN_IGNORE"
[ -L "$ws/.src/cmhanet_ros" ] || ln -sfn "$root" "$ws/.src/cmhanet_ros"
cd "$ws"
echo "sanitize ($mode): building ${targets[*]} (log: ${ws#"$root/"}/build.log)"
catkin_make --source .src -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=$sanitizers" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=$sanitizers" -j"$(nproc)" "${targets[@]}" >build.log 2>&1 ||
  { grep -E "error" -A3 build.log | head -40; exit 1; }
for t in "${tests[@]}"; do
  echo "sanitize ($mode): $t"
  "$ws/devel/lib/cmhanet_ros/$t" --gtest_brief=1 >"$ws/$t.log" 2>&1 || { tail -40 "$ws/$t.log"; exit 1; }
  grep -E "PASSED|FAILED" "$ws/$t.log"
done
[ "$mode" = thread ] || exit 0

# The node under TSan, in a real roscore with a bag. threads:=1: an OpenMP pool
# (libgomp is not instrumented) would hide its synchronisation and report false races.
echo "sanitize ($mode): rostest concurrency.test against the ThreadSanitizer node"
rm -f "$ws"/tsan-report.*
export TSAN_OPTIONS="log_path=$ws/tsan-report second_deadlock_stack=1"
set +u
source "$ws/devel/setup.bash"
set -u
rostest cmhanet_ros concurrency.test threads:=1 >"$ws/rostest.log" 2>&1 || { tail -40 "$ws/rostest.log"; exit 1; }
grep -E "RESULT|TESTS" "$ws/rostest.log"
if grep -l "ThreadSanitizer" "$ws"/tsan-report.* >/dev/null 2>&1; then
  grep -h -A30 "WARNING: ThreadSanitizer" "$ws"/tsan-report.* | head -80
  echo "sanitize ($mode): ThreadSanitizer reports in ${ws#"$root/"}/tsan-report.*" >&2
  exit 1
fi
echo "sanitize ($mode): no ThreadSanitizer report"
