#!/usr/bin/env bash
# Map round trip, live at 1x: replays a bag through the node with the network and
# saves its map (~save_map), then replays it again with that map as map_file.
# Reports the second run's time to localise in the map (bag seconds from its
# first frame to its first map -> odom), the TUM benchmark's Horn-aligned ATE of
# both runs' frames in the map as published, how far the second run's frames lie
# from the first run's in the same map frame (no alignment), the map's size on
# disk per keyframe and the manager's peak RSS in each run.
#   bench/map_round_trip.sh [--bag FILE] [--out DIR]
# Default bag: redkitchen 700-999 (bench/replay_bench.sh builds it from ../shared/data).
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
bag="$root/build/bags/redkitchen-700-999.bag" out="$root/bench/results/map-round-trip"
while [ $# -gt 0 ]; do
  case "$1" in
    --bag) bag=$(realpath "$2"); shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -f "$bag" ] || { echo "no bag $bag: bench/replay_bench.sh --bags val builds it" >&2; exit 2; }
mkdir -p "$out"
out=$(realpath "$out")
set +u
source "$root/build/ws/devel/setup.bash"
set -u
# Peak RSS (VmHWM) of the nodelet manager while `roslaunch` runs, in MB.
peak_rss() {
  local peak=0 pid
  while kill -0 "$1" 2>/dev/null; do
    pid=$(pgrep -f "nodelet manager __name:=cmhanet_manager" | head -1 || true)
    [ -n "$pid" ] && peak=$(awk -v p="$peak" '/VmHWM/ { print ($2 > p ? $2 : p) }' "/proc/$pid/status" 2>/dev/null || echo "$peak")
    sleep 1
  done
  echo $((peak / 1024))
}
run() {  # name, extra launch arguments
  local name=$1
  shift
  roslaunch cmhanet_ros replay.launch bag:="$bag" output:=log report:=true report_json:="$out/$name.json" \
    report_tum:="$out/$name" "$@" >"$out/$name.log" 2>&1 &
  local launch=$!
  peak_rss "$launch" >"$out/$name.rss"
  wait "$launch" || true
}
rm -rf "$out/map"
run first save_map:="$out/map"
run second map_file:="$out/map"
keyframes=$(/usr/bin/python3 -c "import json; print(json.load(open('$out/first.json'))['saved_map']['keyframes'])")
bytes=$(du -sb "$out/map" | cut -f1)
"$root/scripts/with_ros.sh" /usr/bin/python3 - "$out" "$keyframes" "$bytes" "$root/scripts" <<'PY'
import json, sys
out, keyframes, size, scripts = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
sys.path.insert(0, scripts)
import numpy as np
from trajectory import associate, read_tum
first, second = (json.load(open(f"{out}/{n}.json")) for n in ("first", "second"))
rss = [open(f"{out}/{n}.rss").read().strip() for n in ("first", "second")]
a, b = read_tum(f"{out}/second.map.tum"), read_tum(f"{out}/first.map.tum")
pairs = associate(a, b)
apart = float(np.sqrt(np.mean([np.sum((a[s][:3, 3] - b[t][:3, 3]) ** 2) for s, t in pairs]))) if pairs else None
def cm(v):
    return "-" if v is None else f"{100 * v:.2f} cm"
after = second.get("map_localised_after_s")
print(f"map: {keyframes} keyframes, {size / keyframes / 1e6:.2f} MB per keyframe on disk")
print(f"first run:  tracked {first['tracked']}/{first['frames_in_bag']}, ATE odometry {cm(first['ate_m'])}, "
      f"in the map as published {cm(first['map_ate_m'])}; peak RSS {rss[0]} MB")
print(f"second run: tracked {second['tracked']}/{second['frames_in_bag']}, localised "
      + (f"{after:.2f} s after its first frame" if after is not None else "never")
      + f", ATE in the map as published {cm(second['map_ate_m'])}; its frames {cm(apart)} from the first run's "
      f"in the map ({len(pairs)} frames); peak RSS {rss[1]} MB")
json.dump({"map_keyframes": keyframes, "map_bytes_per_keyframe": size / keyframes, "first": first, "second": second,
           "second_from_first_m": apart, "peak_rss_mb": rss}, open(f"{out}/summary.json", "w"), indent=1)
PY
