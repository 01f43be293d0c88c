#!/usr/bin/env bash
# The runs bench/research/fit_success.py chooses the success test on: training scenes only
# (redkitchen 0-699: the 108 train-tune pairs and 119 far ones; TUM fr1/rpy: its 300
# training pairs and 104 far ones), each front end (the network alone: --classical-fallback false), on the pairs as
# they are and on the ground truth slid along each target's dominant plane
# (--perturb-plane: the hard negatives of plane-rich rooms). Then the fit.
#   bench/research/fit_runs.sh [DATA (default ../shared/data)] [OUT (default bench/results/fit)]
# The runs are research/training_runs.sh's (an hour on 2 cores), of which these. Never the validation sets (redkitchen 700-999, TUM fr3 cabinet).
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/../.." && pwd)
data=${1:-$root/../shared/data}
out=${2:-$root/bench/results/fit}
"$root/bench/research/training_runs.sh" "$data" "$out"
runs=()
for name in tune rpy far rpy-far tune-slide rpy-slide; do
  runs+=("$out/$name-classical.json" "$out/$name-cmhanet.json")
done
/usr/bin/python3 "$root/bench/research/fit_success.py" --tighten-only "${runs[@]}"
