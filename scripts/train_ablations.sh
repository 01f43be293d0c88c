#!/usr/bin/env bash
# Retrained ablations, as the paper's tables: the full model and one variant per
# switch (image branch off; aggregation attention off; hybrid attention off),
# each trained STEPS steps from the same initialisation (INIT, default the
# committed checkpoint) with the same learning rate (LR, default where the
# committed run had decayed to), two at a time on one thread each, then the
# last step of each exported to models/ablations/ (the same step for every row:
# no variant gets to pick its best). `ABLATIONS=1 make bench` benchmarks them.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
steps=${STEPS:-1000}
init=${INIT:-$root/models/checkpoint.pt}
lr=${LR:-0.000064}
mkdir -p "$root/models/ablations" "$root/training/runs"
variants=(full no-image_branch no-aggregation_attention no-hybrid_attention)

train() {  # variant
  local run="$root/training/runs/ablation-$1" switch=()
  [ "$1" = full ] || switch=("model.${1#no-}=false")
  rm -rf "$run"
  "$root/scripts/with_ros.sh" /usr/bin/python3 -m training.train --init "$init" --run "$run" --steps "$steps" \
    --val-pairs 24 --set "${switch[@]}" train.threads=1 "train.learning_rate=$lr" >"$run.log" 2>&1
}

for ((i = 0; i < ${#variants[@]}; i += 2)); do
  train "${variants[i]}" &
  first=$!
  train "${variants[i + 1]}"
  wait "$first"
done
for variant in "${variants[@]}"; do
  "$root/scripts/with_ros.sh" /usr/bin/python3 -m training.export \
    --checkpoint "$root/training/runs/ablation-$variant/last.pt" --out "$root/models/ablations/cmhanet-$variant.pt"
done
