#!/usr/bin/env bash
# The runs bench/research/fit_success.py chooses the success test on: training scenes only
# (redkitchen 0-699: the 108 train-tune pairs and 119 far ones; TUM fr1/rpy: its 300
# training pairs and 104 far ones), each front end (the network alone: --classical-fallback false), on the pairs as
# they are and on the ground truth slid along each target's dominant plane
# (--perturb-plane: the hard negatives of plane-rich rooms). Then the fit.
#   bench/research/fit_runs.sh [DATA (default ../shared/data)] [OUT (default bench/results/fit)]
# About 35 minutes on 2 cores. Never the validation sets (redkitchen 700-999, TUM fr3 cabinet).
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/../.." && pwd)
data=${1:-$root/../shared/data}
out=${2:-$root/bench/results/fit}
bench="$root/build/ws/devel/lib/cmhanet_ros/cmhanet_bench"
mkdir -p "$out"
runs=()
run() {  # name frames pairs [extra options]
  local name=$1 frames=$2 pairs=$3
  shift 3
  for front_end in classical cmhanet; do
    local extra=()
    [ "$front_end" = cmhanet ] && extra=(--method cmhanet --model "$root/models/cmhanet.pt" --classical-fallback false)
    echo "== $name, $front_end"
    "$bench" --frames "$frames" --pairs "$pairs" --threads 2 "${extra[@]}" "$@" --json "$out/$name-$front_end.json" \
      | head -3
    runs+=("$out/$name-$front_end.json")
  done
}
slide=(--perturb-deg 40 --perturb-m 0.4 --perturb-plane)
run tune "$data/7scenes-redkitchen" "$root/bench/pairs/redkitchen-train-tune.txt"
run rpy "$data/tum-fr1-rpy" "$data/pairs/tum-fr1-rpy-train.txt"
# Frames 20-450 apart, about half below 0.3 overlap: where the front ends give real
# wrong answers (made by cmhanet_make_pairs --gaps 60,120,200,300,450 --stride 20 on
# redkitchen, frames >= 700 dropped; --gaps 40,80,130,200,260 --stride 10 on fr1/rpy).
run far "$data/7scenes-redkitchen" "$root/bench/pairs/redkitchen-train-far.txt"
run rpy-far "$data/tum-fr1-rpy" "$root/bench/pairs/tum-fr1-rpy-train-far.txt"
run tune-slide "$data/7scenes-redkitchen" "$root/bench/pairs/redkitchen-train-tune.txt" "${slide[@]}" --seed 1
run rpy-slide "$data/tum-fr1-rpy" "$data/pairs/tum-fr1-rpy-train.txt" "${slide[@]}" --seed 2
/usr/bin/python3 "$root/bench/research/fit_success.py" --tighten-only "${runs[@]}"
