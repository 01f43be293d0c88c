#!/usr/bin/env bash
# The sets that may choose a default (training frames only, never validation):
# four sets of real training pairs, the four synthetic-view sets of `make bench`,
# the two plane-only sets and two sets of impostors (pairs that share no surface).
# Runs cmhanet_bench on each, the network alone on one thread unless the arguments
# say otherwise, two sets at a time, and prints each set's right answers, those
# below 0.3 overlap and its claim precision (the impostors: their claims).
# The network's rules and defaults are chosen on these numbers, never on validation
# (doc/decisions/tuning-sets.md); research/validation_veto.sh only vetoes.
# usage: tuning_sets.sh DATA OUT [cmhanet_bench options...]
#        SETS="train-tune synthetic-rpy ..." limits the sets.
# shellcheck source=bench/research/rule_run_args.sh
. "$(dirname "$0")/rule_run_args.sh"
made="$root/bench/results"
"$root/bench/make_synthetic_sets.sh" "$data" "$made/synthetic-views"
rk=$data/7scenes-redkitchen
rpy=$data/tum-fr1-rpy
# Every third fr1/rpy training pair: the set keeps a run on one core near ten minutes.
awk '!/^#/ && (n++ % 3 == 0)' "$data/pairs/tum-fr1-rpy-train.txt" >"$made/tum-fr1-rpy-train-third.txt"
# shellcheck source=bench/generated_sets.sh
. "$root/bench/generated_sets.sh"
planar_sources="$root/bench/research/make_planar_set.py $root/training/planar_scene.py $root/training/data.py"
planar_sources+=" $root/bench/make_synthetic_views.py"
planar() {  # name, frames, pairs, extra arguments: made again only when the cropper or they change
  local name=$1 frames=$2 pairs=$3
  shift 3
  generated_set "$made/$name" "$planar_sources $pairs" "$root/scripts/with_ros.sh" /usr/bin/python3 \
    "$root/bench/research/make_planar_set.py" --frames "$frames" --pairs "$pairs" --out "$made/$name" "$@"
}
planar planar-rk "$rk" "$root/bench/pairs/redkitchen-train-tune.txt"
planar planar-rpy "$rpy" "$data/pairs/tum-fr1-rpy-train.txt" --every 3 --max-frame 1000000
all=("train-tune $rk $root/bench/pairs/redkitchen-train-tune.txt"
     "rpy-third $rpy $made/tum-fr1-rpy-train-third.txt"
     "rk-far $rk $root/bench/pairs/redkitchen-train-far.txt"
     "rpy-far $rpy $root/bench/pairs/tum-fr1-rpy-train-far.txt")
for name in rk rk-lens rpy rpy-lens; do
  all+=("synthetic-$name $made/synthetic-views/$name $made/synthetic-views/$name/pairs.txt")
done
all+=("planar-rk $made/planar-rk $made/planar-rk/pairs.txt" "planar-rpy $made/planar-rpy $made/planar-rpy/pairs.txt")
# Pairs that share no surface (bench/pairs/*-impostors.txt): every claim there is wrong.
all+=("impostor-rk $rk $root/bench/pairs/redkitchen-train-impostors.txt"
      "impostor-rpy $rpy $root/bench/pairs/tum-fr1-rpy-train-impostors.txt")
wanted=${SETS:-}
jobs=0
for set in "${all[@]}"; do
  read -r name frames pairs <<<"$set"
  if [ -n "$wanted" ] && [[ " $wanted " != *" $name "* ]]; then continue; fi
  "$bin/cmhanet_bench" --frames "$frames" --pairs "$pairs" --threads 1 --method cmhanet --classical-fallback false "$@" \
    --json "$out/$name.json" >"$out/$name.log" 2>&1 &
  jobs=$((jobs + 1))
  if [ $jobs -ge 2 ]; then wait -n; jobs=$((jobs - 1)); fi
done
wait
/usr/bin/python3 "$root/bench/research/tuning_summary.py" "$out"
