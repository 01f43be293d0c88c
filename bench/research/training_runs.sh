#!/usr/bin/env bash
# The runs the registrar's fits read (research/fit_confidence.py: its confidence;
# research/fit_runs.sh: its success test):
# training scenes only (redkitchen 0-699, TUM fr1/rpy), each front end (the network
# alone: --classical-fallback false): the near and far training pairs, the ground
# truth slid along each target's dominant plane and refined by ICP (hard negatives
# that fit the geometry as well as right answers), the synthetic second views
# through other lenses and sensors, plane-only textureless pairs, and the impostor
# pairs (no shared surface: every answer wrong). Never the validation sets (redkitchen 700-999, TUM fr3 cabinet).
#   bench/research/training_runs.sh [DATA (default ../shared/data)] [OUT (default bench/results/confidence)]
# About an hour on 2 cores. BIN (and LD_LIBRARY_PATH) run another build's tools.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/../.." && pwd)
data=${1:-$root/../shared/data}
out=${2:-$root/bench/results/confidence}
bench="${BIN:-$root/build/ws/devel/lib/cmhanet_ros}/cmhanet_bench"
mkdir -p "$out"
run() {  # name frames pairs [extra options]
  local name=$1 frames=$2 pairs=$3
  shift 3
  for front_end in classical cmhanet; do
    local extra=()
    [ "$front_end" = cmhanet ] && extra=(--method cmhanet --model "$root/models/cmhanet.pt" --classical-fallback false)
    [ -s "$out/$name-$front_end.json" ] && continue  # a run already made
    echo "== $name, $front_end"
    "$bench" --frames "$frames" --pairs "$pairs" --threads 2 "${extra[@]}" "$@" --json "$out/$name-$front_end.json" \
      | head -3
  done
}
rk=$data/7scenes-redkitchen
rpy=$data/tum-fr1-rpy
slide=(--perturb-deg 40 --perturb-m 0.4 --perturb-plane)
run tune "$rk" "$root/bench/pairs/redkitchen-train-tune.txt"
run rpy "$rpy" "$data/pairs/tum-fr1-rpy-train.txt"
run far "$rk" "$root/bench/pairs/redkitchen-train-far.txt"
run rpy-far "$rpy" "$root/bench/pairs/tum-fr1-rpy-train-far.txt"
run tune-slide "$rk" "$root/bench/pairs/redkitchen-train-tune.txt" "${slide[@]}" --seed 1
run rpy-slide "$rpy" "$data/pairs/tum-fr1-rpy-train.txt" "${slide[@]}" --seed 2
run impostor-rk "$rk" "$root/bench/pairs/redkitchen-train-impostors.txt"
run impostor-rpy "$rpy" "$root/bench/pairs/tum-fr1-rpy-train-impostors.txt"
# The ground truth moved anywhere by up to 40 deg / 0.8 m, then ICP: near misses of every kind.
run tune-perturb "$rk" "$root/bench/pairs/redkitchen-train-tune.txt" --perturb-deg 40 --perturb-m 0.8 --seed 3
awk '!/^#/ && (n++ % 3 == 0)' "$data/pairs/tum-fr1-rpy-train.txt" >"$out/tum-fr1-rpy-train-third.txt"
run rpy-perturb "$rpy" "$out/tum-fr1-rpy-train-third.txt" --perturb-deg 40 --perturb-m 0.8 --seed 4
# Plane-only, textureless training pairs (research/make_planar_set.py): the plain
# rooms where a pose that lays the floor on itself fits as well as the truth; their
# own answers and their ground truth slid along the plane.
# shellcheck source=bench/generated_sets.sh
. "$root/bench/generated_sets.sh"
planar_sources="$root/bench/research/make_planar_set.py $root/training/planar_scene.py $root/training/data.py"
planar_sources+=" $root/bench/make_synthetic_views.py"
made="$root/bench/results"
planar() {  # name, frames, pairs, extra arguments
  local name=$1 frames=$2 pairs=$3
  shift 3
  generated_set "$made/$name" "$planar_sources $pairs" "$root/scripts/with_ros.sh" /usr/bin/python3 \
    "$root/bench/research/make_planar_set.py" --frames "$frames" --pairs "$pairs" --out "$made/$name" "$@"
  run "$name" "$made/$name" "$made/$name/pairs.txt"
  run "$name-slide" "$made/$name" "$made/$name/pairs.txt" "${slide[@]}" --seed 5
}
planar planar-rk "$rk" "$root/bench/pairs/redkitchen-train-tune.txt"
planar planar-rpy "$rpy" "$data/pairs/tum-fr1-rpy-train.txt" --every 3 --max-frame 1000000
"$root/bench/make_synthetic_sets.sh" "$data" "$root/bench/results/synthetic-views"
for name in rk rk-lens rpy rpy-lens; do
  views=$root/bench/results/synthetic-views/$name
  run "synthetic-$name" "$views" "$views/pairs.txt"
done
