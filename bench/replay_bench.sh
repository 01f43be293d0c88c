#!/usr/bin/env bash
# Live benchmark: replays bags at 1x through the real node and
# reports, per run, frames synchronised / tracked / dropped / lost /
# relocalised, stamp-to-tf latency, tracker time and the trajectory error, next
# to Open3D's RGB-D odometry on the same frames (those the node tracked live,
# and every frame offline).
#   bench/replay_bench.sh [--json FILE] [--load N] [--methods "cmhanet classical"] [--bags "shipped val stress loop train rpy"]
#                         [--no-peers] [--config FILE]
# Bags: shipped = test/data (redkitchen 100-179); val = redkitchen 700-999 and
# stress = the same with the lens covered for 20 frames, then 40 frames on; for
# loop closing: loop = redkitchen 700-999 there and back (even frames out, odd
# frames back), train = redkitchen 0-699 (it revisits 130-340 at 490-670), rpy =
# TUM fr1/rpy (every second frame: 15 Hz). All but shipped are built here from
# ../shared/data by scripts/make_bag.py, not shipped. Each run reports the TUM
# benchmark's Horn-aligned ATE of the odometry and of the frames in the map as
# published (map -> odom then), and at the final map's keyframes (~map_path) that
# of the odometry and of the map ("kf odom", "kf map").
# --load N runs N busy processes beside the node (a loaded robot computer).
# --config FILE: the node's parameters (default config/cmhanet.yaml), e.g. to
# compare a setting against the default on the same machine and load.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
out="$root/bench/results"
json="" load=0 methods="cmhanet classical" bags="shipped val stress loop train rpy" peers_too=1
config="$root/config/cmhanet.yaml"
while [ $# -gt 0 ]; do
  case "$1" in
    --json) json=$2; shift 2 ;;
    --load) load=$2; shift 2 ;;
    --methods) methods=$2; shift 2 ;;
    --bags) bags=$2; shift 2 ;;
    --no-peers) peers_too=0; shift ;;
    --config) config=$(realpath "$2"); shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out" "$root/build/bags"
kitchen="$root/../shared/data/7scenes-redkitchen"
bag_path() {
  case "$1" in
    shipped) echo "$root/build/test_frames.bag" ;;
    val) echo "$root/build/bags/redkitchen-700-999.bag" ;;
    stress) echo "$root/build/bags/redkitchen-700-999-covered.bag" ;;
    loop) echo "$root/build/bags/redkitchen-700-999-round-trip.bag" ;;
    train) echo "$root/build/bags/redkitchen-0-699.bag" ;;
    rpy) echo "$root/build/bags/tum-fr1-rpy.bag" ;;
  esac
}
frames_of() { [ "$1" = shipped ] && echo "$root/test/data" || echo "$kitchen"; }
first_of() { [ "$1" = shipped ] && echo 100 || echo 700; }
for b in $bags; do
  bag=$(bag_path "$b")
  [ -f "$bag" ] && continue
  case "$b" in
    shipped) /usr/bin/python3 "$root/scripts/make_bag.py" --out "$bag" ;;
    val) /usr/bin/python3 "$root/scripts/make_bag.py" --frames "$kitchen" --first 700 --last 999 --out "$bag" ;;
    stress) /usr/bin/python3 "$root/scripts/make_bag.py" --frames "$kitchen" --first 700 --last 999 \
      --cover 100,20,40 --out "$bag" ;;
    loop) /usr/bin/python3 "$root/scripts/make_bag.py" --frames "$kitchen" --first 700 --last 999 --round-trip \
      --out "$bag" ;;
    train) /usr/bin/python3 "$root/scripts/make_bag.py" --frames "$kitchen" --first 0 --last 699 --out "$bag" ;;
    rpy) /usr/bin/python3 "$root/scripts/make_bag.py" --frames "$root/../shared/data/tum-fr1-rpy" --rate 15 \
      --out "$bag" ;;
  esac
done
set +u
source "$root/build/ws/devel/setup.bash"
set -u

busy=()
for _ in $(seq 1 "$load"); do
  (while :; do :; done) &
  busy+=($!)
done
trap '[ ${#busy[@]} -eq 0 ] || kill "${busy[@]}" 2>/dev/null || true' EXIT

runs=()
for b in $bags; do
  for m in $methods; do
    model=none
    [ "$m" = cmhanet ] && model="$root/models/cmhanet.pt"
    name="replay-$b-$m"
    roslaunch cmhanet_ros replay.launch bag:="$(bag_path "$b")" output:=log report:=true model:="$model" config:="$config" \
      report_json:="$out/$name.json" >"$out/$name.log" 2>&1 || true
    runs+=("$out/$name.json")
  done
done
[ ${#busy[@]} -eq 0 ] || kill "${busy[@]}" 2>/dev/null || true
busy=()

# Open3D on the shipped and val frames: the frames the first method tracked live, and every frame.
peers=()
for b in $bags; do
  case "$b" in shipped | val) ;; *) continue ;; esac
  [ "$peers_too" = 0 ] && continue
  first_method=${methods%% *}
  # Frame numbers of the live trajectory, then of every frame in the bag.
  read -r numbers every < <(/usr/bin/python3 -c "
import json; d = json.load(open('$out/replay-$b-$first_method.json')); first = $(first_of "$b")
live = [first + round((t['stamp'] - 1000.0) * 30) for t in d['trajectory']]
print(','.join(map(str, live)) or '-', ','.join(str(first + k) for k in range(d['frames'])))")
  [ "$numbers" != - ] || continue
  OMP_NUM_THREADS=2 "$root/scripts/with_ros.sh" /usr/bin/python3 "$root/bench/odometry_peer.py" --frames "$(frames_of "$b")" \
    --numbers "$numbers" --json "$out/open3d-$b-live.json" >/dev/null
  OMP_NUM_THREADS=2 "$root/scripts/with_ros.sh" /usr/bin/python3 "$root/bench/odometry_peer.py" --frames "$(frames_of "$b")" \
    --numbers "$every" --json "$out/open3d-$b-every.json" >/dev/null
  peers+=("$b:live:$out/open3d-$b-live.json" "$b:every:$out/open3d-$b-every.json")
done

/usr/bin/python3 - "$json" "$load" "${#runs[@]}" "${runs[@]}" "${peers[@]}" <<'PY'
import datetime, json, os, platform, sys
target, load, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
runs = [json.load(open(p)) for p in sys.argv[4:4 + n] if os.path.exists(p)]
peers = []
for spec in sys.argv[4 + n:]:
    bag, kind, path = spec.split(":", 2)
    d = json.load(open(path))
    peers.append({"method": f"open3d_rgbd_odometry_{'same_frames' if kind == 'live' else 'every_frame_offline'}",
                  "bag": bag, "frames": d["poses"], "rmse_m": d["ate_rmse_m"], "worst_m": d["max_translation_error_m"],
                  "worst_deg": d["max_rotation_error_deg"], "tracker_ms_median": 1000 * d["median_time_s"]})
names = ["method", "bag", "frames", "synchronised", "tracked", "dropped", "lost", "relocalised", "latency_median_ms",
         "latency_p95_ms", "tracker_ms_median", "rmse_m", "worst_m", "worst_deg", "position_within_2sigma",
         "ate_m", "map_ate_m", "rpe_1s_m", "map_rpe_1s_m", "loop_candidates", "loop_closures_accepted",
         "loop_closures_rejected", "map_keyframe_ate_m", "odom_keyframe_ate_m", "map_loop_closures"]
def cell(v, digits):
    return "-" if v is None else (f"{v:.{digits}f}" if isinstance(v, float) else str(v))
print(f"replay at 1x through the node, {os.cpu_count()} cores, --load {load}")
print(f"{'method':<10}{'bag':<34}{'frames':>7}{'sync':>6}{'track':>6}{'drop':>6}{'lost':>6}{'reloc':>6}"
      f"{'lat med':>8}{'p95':>6}{'trk ms':>7}{'RMSE m':>8}{'worst m':>8}{'deg':>6}{'recov s':>8}{'2sig %':>7}"
      f"{'ATE odom':>9}{'map':>6}{'kf odom':>8}{'kf map':>7}{'loops':>6}")
for r in runs:
    print(f"{r['method']:<10}{r['bag']:<34}{r['frames']:>7}{r['synchronised']:>6}{r['tracked']:>6}{r['dropped']:>6}"
          f"{r['lost']:>6}{r['relocalised']:>6}{cell(r['latency_median_ms'], 0):>8}{cell(r['latency_p95_ms'], 0):>6}"
          f"{cell(r['tracker_ms_median'], 1):>7}{cell(r['rmse_m'], 3):>8}{cell(r['worst_m'], 3):>8}"
          f"{cell(r['worst_deg'], 1):>6}{cell(r['recovery_s_max'], 2):>8}"
          f"{cell(None if r.get('position_within_2sigma') is None else 100 * r['position_within_2sigma'], 1):>7}"
          f"{cell(r.get('ate_m'), 3):>9}{cell(r.get('map_ate_m'), 3):>6}{cell(r.get('odom_keyframe_ate_m'), 3):>8}"
          f"{cell(r.get('map_keyframe_ate_m'), 3):>7}{cell(r.get('map_loop_closures'), 0):>6}")
for p in peers:
    print(f"{p['method']:<44} {p['bag']:<8}{p['frames']:>7} poses, RMSE {p['rmse_m']:.3f} m, worst {p['worst_m']:.3f} m"
          f" / {p['worst_deg']:.1f} deg, {p['tracker_ms_median']:.0f} ms per frame")
if target:
    with open(target, "w") as f:
        json.dump({"date": datetime.date.today().isoformat(), "machine": f"{platform.node()}, {os.cpu_count()} cores",
                   "load": load, "runs": [{k: r.get(k) for k in names} | {"recovery_s_max": r.get("recovery_s_max"),
                   "tf_while_lost": r.get("tf_while_lost"), "keyframe_checks": r.get("keyframe_checks"),
                   "keyframe_disagreements": r.get("keyframe_disagreements")} for r in runs],
                   "peers": peers}, f, indent=1)
    print(f"wrote {target}")
PY
