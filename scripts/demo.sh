#!/usr/bin/env bash
# The main job: replay the shipped frames as a bag through the live node (no
# camera, no display), print per-keyframe errors against ground truth and a
# summary, and write a PNG of the estimated against the true trajectory.
# RVIZ=1 opens RViz as well.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
bag="$root/build/test_frames.bag"
[ -f "$bag" ] || /usr/bin/python3 "$root/scripts/make_bag.py" --out "$bag"
png="$root/build/demo_trajectory.png"
set +u  # setup.bash reads unset variables
source "$root/build/ws/devel/setup.bash"
set -u
rviz=false
[ "${RVIZ:-0}" = "1" ] && rviz=true
echo "Replaying $bag (7-Scenes redkitchen 100-179, 30 Hz) through cmhanet_ros ..."
roslaunch cmhanet_ros replay.launch bag:="$bag" rviz:="$rviz" output:=log report:=true report_png:="$png" \
  report_json:="$root/build/demo_report.json" 2>&1 |
  grep -vE "^\[ INFO\]|^\s*$|REQUIRED process|killing on exit|shutting down processing|process\[|Initiating shutdown|=====|log file:|finished cleanly|done.?$" || true
