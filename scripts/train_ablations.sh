#!/usr/bin/env bash
# Retrained ablations: the default model's weights fine-tuned with one branch
# switched off (image branch; hybrid attention), STEPS steps each, both at once
# on one thread each, then exported to models/ablations/. `ABLATIONS=1 make
# bench` benchmarks them next to the default model. The fair comparison is the
# default model fine-tuned as many steps further with everything on.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
steps=${STEPS:-1000}
init=${INIT:-$root/training/runs/default/last.pt}
[ -f "$init" ] || init="$root/models/checkpoint.pt"
mkdir -p "$root/models/ablations"
pids=()
for switch in image_branch hybrid_attention; do
  run="$root/training/runs/no-$switch"
  "$root/scripts/with_ros.sh" /usr/bin/python3 -m training.train --init "$init" --run "$run" --steps "$steps" \
    --set "model.$switch=false" train.threads=1 >"$run.log" 2>&1 &
  pids+=($!)
done
for pid in "${pids[@]}"; do wait "$pid"; done
for switch in image_branch hybrid_attention; do
  "$root/scripts/with_ros.sh" /usr/bin/python3 -m training.export --checkpoint "$root/training/runs/no-$switch/best.pt" \
    --out "$root/models/ablations/cmhanet-no-$switch.pt"
done
