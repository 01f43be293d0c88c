#!/usr/bin/env bash
# The main job: replay the shipped frames as a bag through the live node (no
# camera, no display), print per-keyframe errors against ground truth and a
# summary, and write a PNG of the estimated against the true trajectory.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
bag="$root/build/test_frames.bag"
[ -f "$bag" ] || /usr/bin/python3 "$root/scripts/make_bag.py" --out "$bag"
png="$root/build/demo_trajectory.png"
set +u  # setup.bash reads unset variables
source "$root/build/ws/devel/setup.bash"
set -u
# RVIZ=1: RViz on your display. Otherwise, where Xvfb and ImageMagick are installed
# (make setup), RViz runs on a virtual display and build/demo_rviz.png is a
# screenshot of it after the bag, taken while the report holds the launch open.
rviz=false hold=0 xvfb_pid="" shooter=""
shot="$root/build/demo_rviz.png"
json="$root/build/demo_report.json"
if [ "${RVIZ:-0}" = "1" ]; then
  rviz=true
elif command -v Xvfb > /dev/null && command -v import > /dev/null; then
  exec 3< <(Xvfb -displayfd 1 -screen 0 1400x900x24 -nolisten tcp 2> /dev/null & echo "pid $!")
  read -r _ xvfb_pid <&3
  read -r display <&3  # Xvfb writes the display number it took once it is ready
  export DISPLAY=":$display"
  trap 'kill $xvfb_pid 2> /dev/null || true' EXIT
  rviz=true hold=8
  rm -f "$shot" "$json"
  (
    for _ in $(seq 600); do [ -f "$json" ] && break; sleep 0.5; done
    sleep 4  # RViz draws the last messages (path, keyframe cloud, markers are latched)
    import -display "$DISPLAY" -window root "$shot"
    rosnode kill /cmhanet_rviz > /dev/null 2>&1 || true
  ) &
  shooter=$!
fi
echo "Replaying $bag (7-Scenes redkitchen 100-179, 30 Hz) through cmhanet_ros ..."
roslaunch cmhanet_ros replay.launch bag:="$bag" rviz:="$rviz" output:=log report:=true report_png:="$png" \
  report_json:="$json" hold:="$hold" 2>&1 |
  grep -vE "^\[ INFO\]|^\s*$|REQUIRED process|killing on exit|shutting down processing|process\[|Initiating shutdown|=====|log file:|finished cleanly|done.?$" || true
# No report (the launch failed): no screenshot to wait for.
if [ -n "$shooter" ]; then
  [ -f "$json" ] || kill "$shooter" 2> /dev/null || true
  wait "$shooter" || true
fi
if [ -f "$shot" ]; then echo "RViz screenshot: $shot"; fi
