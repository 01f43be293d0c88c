#!/usr/bin/env bash
# The registrar's answers on every bench set, without the peers or the tables:
#   bench/answers.sh DATA OUT
# writes OUT/<set>/{classical,cmhanet,cmhanet-network-only}.json as make bench does,
# for bench/same_answers.py to compare against another build's (a refactor keeps
# every default's answers). About 15 minutes on 2 cores.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
# BIN (and LD_LIBRARY_PATH) run a copy of another build while this one is rebuilt.
bin=${BIN:-"$root/build/ws/devel/lib/cmhanet_ros"}
data=${1:?usage: bench/answers.sh DATA OUT}
out=${2:?usage: bench/answers.sh DATA OUT}
threads=${THREADS:-2}
source "$root/bench/sets.sh"
bench_sets "$data"
model="$root/models/cmhanet.pt"
for set in "${sets[@]}"; do
  read -r name frames pairs <<<"$set"
  mkdir -p "$out/$name"
  echo "== $name"
  common=(--frames "$frames" --pairs "$pairs" --threads "$threads")
  "$bin/cmhanet_bench" "${common[@]}" --json "$out/$name/classical.json" >/dev/null
  "$bin/cmhanet_bench" "${common[@]}" --method cmhanet --model "$model" --json "$out/$name/cmhanet.json" >/dev/null
  "$bin/cmhanet_bench" "${common[@]}" --method cmhanet --model "$model" --classical-fallback false \
    --json "$out/$name/cmhanet-network-only.json" >/dev/null
done
