#!/usr/bin/env bash
# `make bench`: ours and the Open3D peer on the same pairs, in one go, then both
# tables and the ratio of median times. Uses the 80 validation pairs when the
# shared data is there (DATA=../shared/data), else the shipped frames.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
bin="$root/build/ws/devel/lib/cmhanet_ros"
data=${1:-}
if [ -n "$data" ] && [ -d "$data/7scenes-redkitchen" ]; then
  frames="$data/7scenes-redkitchen"
  pairs="$data/pairs/redkitchen-val.txt"
else
  frames="$root/test/data"
  pairs="$root/test/data/pairs.txt"
fi
threads=${THREADS:-2}
out="$root/bench/results"
mkdir -p "$out"
echo "pairs: $pairs ($(wc -l <"$pairs") pairs), frames: $frames, threads: $threads"
"$bin/cmhanet_bench" --frames "$frames" --pairs "$pairs" --threads "$threads" --json "$out/classical.json" >/dev/null
OMP_NUM_THREADS=$threads /usr/bin/python3 "$root/bench/peers.py" --frames "$frames" --pairs "$pairs" \
  --threads "$threads" --json "$out/open3d.json" >/dev/null
/usr/bin/python3 "$root/bench/compare.py" "$out/classical.json" "$out/open3d.json"
echo
"$root/bench/replay_bench.sh"
