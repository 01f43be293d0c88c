#!/usr/bin/env bash
# `make sanitize`: the gtests built with AddressSanitizer + UndefinedBehaviorSanitizer
# in their own workspace (build/sanitize), then run; any report fails.
# `make tsan` (scripts/sanitize.sh thread): the node and the nodelets built with
# ThreadSanitizer (build/tsan); the concurrency rostest (services from three
# threads while the worker tracks a looping bag) runs against that build; any
# ThreadSanitizer report about this package's code fails (scripts/tsan_reports.py;
# those wholly inside roscpp, nodelet or log4cxx are counted, not failed).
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
    tests=(test_core test_odometry test_ros_layer test_model_output)
    targets=("${tests[@]}")
    # Leaks are not checked: ROS and libtorch keep process-lifetime singletons.
    export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    ;;
  thread)
    ws="$root/build/tsan"
    sanitizers="thread"
    flags="-fsanitize=thread $common"
    # No gtests here: they run the registrar on 2 OpenMP threads, and libgomp's
    # uninstrumented barriers read as races; the node below runs on one.
    tests=()
    targets=(cmhanet_nodelets registration_node cmhanet_ros_generate_messages_py)
    export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$root/test/tsan.supp"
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

# The node under TSan, in a real roscore with a bag, on one thread: an OpenMP pool
# (libgomp is not instrumented) hides its barriers from TSan and reads as races.
echo "sanitize ($mode): rostest concurrency.test against the ThreadSanitizer node"
rm -f "$ws"/tsan-report.*
export OMP_NUM_THREADS=1 TSAN_OPTIONS="log_path=$ws/tsan-report second_deadlock_stack=1 suppressions=$root/test/tsan.supp"
set +u
source "$ws/devel/setup.bash"
set -u
# TSan slows the node about tenfold: a longer time limit than the plain test's.
rostest cmhanet_ros concurrency.test threads:=1 time_limit:=1500 timeout_scale:=5 >"$ws/rostest.log" 2>&1 ||
  { tail -40 "$ws/rostest.log"; exit 1; }
grep -E "RESULT|TESTS" "$ws/rostest.log"
shopt -s nullglob
reports=("$ws"/tsan-report.*)
[ ${#reports[@]} -eq 0 ] && { echo "sanitize ($mode): no ThreadSanitizer report"; exit 0; }
/usr/bin/python3 "$root/scripts/tsan_reports.py" "${reports[@]}"
