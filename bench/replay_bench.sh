#!/usr/bin/env bash
# Live-node benchmark: replays the shipped bag at real-time rate through the
# node (classical front end, then CMHANet when models/cmhanet.pt is there) and
# reports dropped frames, stamp-to-tf latency (median, p95) and the trajectory
# error, next to Open3D's RGB-D odometry on the same frames as the classical
# replay (at the stride the node managed live) and on every frame.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
out="$root/bench/results"
mkdir -p "$out"
bag="$root/build/test_frames.bag"
[ -f "$bag" ] || /usr/bin/python3 "$root/scripts/make_bag.py" --out "$bag"
set +u
source "$root/build/ws/devel/setup.bash"
set -u
replays=(classical)
roslaunch cmhanet_ros replay.launch bag:="$bag" output:=log report:=true model:=none report_json:="$out/replay-classical.json" \
  >"$out/replay-classical.log" 2>&1 || true
if [ -f "$root/models/cmhanet.pt" ]; then
  replays+=(cmhanet)
  roslaunch cmhanet_ros replay.launch bag:="$bag" output:=log report:=true model:="$root/models/cmhanet.pt" \
    report_json:="$out/replay-cmhanet.json" >"$out/replay-cmhanet.log" 2>&1 || true
fi
numbers=$(/usr/bin/python3 -c "
import json; d = json.load(open('$out/replay-classical.json'))
print(','.join(str(100 + round((t['stamp'] - 1000.0) * 30)) for t in d['trajectory']))")
OMP_NUM_THREADS=${THREADS:-2} /usr/bin/python3 "$root/bench/odometry_peer.py" --frames "$root/test/data" \
  --numbers "$numbers" --json "$out/odometry_same_frames.json" >/dev/null
OMP_NUM_THREADS=${THREADS:-2} /usr/bin/python3 "$root/bench/odometry_peer.py" --frames "$root/test/data" \
  --json "$out/odometry_all_frames.json" >/dev/null
/usr/bin/python3 - "$out" "${replays[@]}" <<'PY'
import json, sys
out = sys.argv[1]
live = {name: json.load(open(f"{out}/replay-{name}.json")) for name in sys.argv[2:]}
same = json.load(open(f"{out}/odometry_same_frames.json"))
every = json.load(open(f"{out}/odometry_all_frames.json"))
for name, r in live.items():
    print(f"replay of the shipped bag at 1x through the node, {name} ({r['frames_in_bag']} frames, 30 Hz):")
    print(f"  synchronised {r['frames_received']}, processed {r['frames_processed']}, dropped by the newest-frame "
          f"policy {r['frames_dropped']}, rejected {r['frames_rejected']}, lost {r['lost']}")
    print(f"  stamp-to-tf latency: median {1000 * r['latency_median_s']:.0f} ms, "
          f"p95 {1000 * r['latency_p95_s']:.0f} ms")
print(f"{'trajectory error':<44}{'poses':>6}{'RMSE (m)':>10}{'worst (m)':>11}{'worst (deg)':>13}")
rows = [(f"cmhanet_ros {name}, live", len(r["trajectory"]), r["ate_rmse_m"], r["max_translation_error_m"],
         r["max_rotation_error_deg"]) for name, r in live.items()]
rows += [("Open3D RGB-D odometry, same frames", same["poses"], same["ate_rmse_m"], same["max_translation_error_m"],
         same["max_rotation_error_deg"]),
         ("Open3D RGB-D odometry, every frame (offline)", every["poses"], every["ate_rmse_m"],
         every["max_translation_error_m"], every["max_rotation_error_deg"])]
for name, n, rmse, worst, rot in rows:
    print(f"{name:<44}{n:>6}{rmse:>10.3f}{worst:>11.3f}{rot:>13.2f}")
PY
