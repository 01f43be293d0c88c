#!/usr/bin/env bash
# `make bench`: ours and the Open3D peer on the same pairs, in one go, then the
# tables and the ratio of median times, for each validation set when the shared
# data is there (DATA=../shared/data), else on the shipped frames; then the live
# replay (bench/replay_bench.sh). Prints the tables and also writes them, with
# the date, the machine and the command, to doc/benchmarks.md (rewritten on every
# run, and only when the whole run succeeded).
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
bin="$root/build/ws/devel/lib/cmhanet_ros"
data=${1:-}
threads=${THREADS:-2}
started=$(date -u '+%Y-%m-%d %H:%M UTC')  # for doc/benchmarks.md
# Each set: name, frames folder, pairs file (bench/sets.sh).
if [ -n "$data" ] && [ -d "$data/7scenes-redkitchen" ]; then
  source "$root/bench/sets.sh"
  bench_sets "$data"
else
  sets=("shipped $root/test/data $root/test/data/pairs.txt")
fi
# SETS="impostor-rk impostor-rpy": only those sets (and the live-node replay only
# when SETS names "replay").
wanted=${SETS:-}
# Each section's stdout is kept in $sections too, for doc/benchmarks.md.
sections=$(mktemp -d)
trap 'rm -rf "$sections"' EXIT
# One set: its header line, the pairs, then compare.py's tables.
bench_set() {  # name, frames folder, pairs file
  local name=$1 frames=$2 pairs=$3
  out="$root/bench/results/$name"
  mkdir -p "$out"
  echo "== $name"
  echo "pairs: $pairs ($(grep -vc "^#" "$pairs") pairs), frames: $frames, threads: $threads"
  "$bin/cmhanet_bench" --frames "$frames" --pairs "$pairs" --threads "$threads" --json "$out/classical.json" >/dev/null
  OMP_NUM_THREADS=$threads "$root/scripts/with_ros.sh" /usr/bin/python3 "$root/bench/peers.py" --frames "$frames" --pairs "$pairs" \
    --threads "$threads" --json "$out/open3d.json" >/dev/null
  runs=("$out/classical.json" "$out/open3d.json")
  model="$root/models/cmhanet.pt"
  if [ -f "$model" ]; then
    "$bin/cmhanet_bench" --frames "$frames" --pairs "$pairs" --threads "$threads" --method cmhanet --model "$model" \
      --json "$out/cmhanet.json" >/dev/null
    runs+=("$out/cmhanet.json")
    # The network alone (no classical retry of rejected results): what the rows below ablate.
    "$bin/cmhanet_bench" --frames "$frames" --pairs "$pairs" --threads "$threads" --method cmhanet --model "$model" \
      --classical-fallback false --json "$out/cmhanet-network-only.json" >/dev/null
    runs+=("$out/cmhanet-network-only.json")
    if [ "${ABLATIONS:-0}" = "1" ] && [[ $name != synthetic-* && $name != impostor-* ]]; then
      # Retrained ablations (make ablations: the full model and each switch off, the
      # same steps from the same checkpoint) when they are there, and always the
      # same weights as the default model with a switch off at inference.
      ablation() {  # model file, label
        local name
        name=$(basename "$1" .pt)
        "$bin/cmhanet_bench" --frames "$frames" --pairs "$pairs" --threads "$threads" --method cmhanet \
          --model "$1" --classical-fallback false --json "$out/$name.json" >/dev/null
        /usr/bin/python3 -c 'import json, sys; p = sys.argv[1]; d = json.load(open(p)); d["method"] += " (" + sys.argv[2] + ")"; json.dump(d, open(p, "w"))' \
          "$out/$name.json" "$2"
        runs+=("$out/$name.json")
      }
      exported="$root/bench/results/at-inference"  # shared with research/validation_veto.sh
      "$root/bench/export_at_inference.sh" "$exported"
      retrained="$root/models/ablations/cmhanet-full.pt"
      [ -f "$retrained" ] && ablation "$retrained" "full, retrained"
      for switch in image_branch aggregation_attention hybrid_attention; do
        retrained="$root/models/ablations/cmhanet-no-$switch.pt"
        [ -f "$retrained" ] && ablation "$retrained" "$switch off, retrained"
        ablation "$exported/cmhanet-no-$switch-at-inference.pt" "$switch off at inference"
      done
    fi
  fi
  "$root/scripts/with_ros.sh" /usr/bin/python3 "$root/bench/compare.py" "${runs[@]}"
  "$root/scripts/with_ros.sh" /usr/bin/python3 "$root/bench/reliability.py" --png "$out/reliability.png" "${runs[@]}"
}
count=0
for set in "${sets[@]}"; do
  read -r name frames pairs <<<"$set"
  if [ -n "$wanted" ] && [[ " $wanted " != *" $name "* ]]; then continue; fi
  count=$((count + 1))
  bench_set "$name" "$frames" "$pairs" | tee "$sections/$(printf %02d $count)-$name.txt"
  echo
done
echo
if [ -z "$wanted" ] || [[ " $wanted " == *" replay "* ]]; then
  "$root/bench/replay_bench.sh" | tee "$sections/99-replay.txt"
fi

# doc/benchmarks.md: this run only, written to a temporary file beside it and
# moved into place, so a run that fails leaves the previous file whole.
mkdir -p "$root/doc"
doc="$root/doc/benchmarks.md"
tmp=$(mktemp "$root/doc/.benchmarks.md.XXXXXX")
trap 'rm -rf "$sections" "$tmp"' EXIT
command="make bench DATA=$data"
[ -n "${MAKELEVEL:-}" ] || command="bench/run_bench.sh${data:+ $data}"
[ -z "${THREADS:-}" ] || command="THREADS=$THREADS $command"
[ -z "$wanted" ] || command="SETS=\"$wanted\" $command"
[ "${ABLATIONS:-0}" != 1 ] || command="ABLATIONS=1 $command"
cpu=$(awk -F': *' '/^model name/ {print $2; exit}' /proc/cpuinfo 2>/dev/null || true)
{
  echo "# Benchmarks"
  echo
  echo "Written by \`make bench\` (bench/run_bench.sh); every run replaces this file."
  echo
  echo "- date: $started (finished $(date -u '+%Y-%m-%d %H:%M UTC'))"
  echo "- machine: $(nproc) cores, ${cpu:-unknown CPU}, no GPU"
  echo "- command: \`$command\`"
  if [ -n "$data" ] && [ -d "$data/7scenes-redkitchen" ]; then
    echo "- data: \`$data\` ($(realpath "$data"))"
  else
    echo "- data: none, the shipped frames (test/data)"
  fi
  echo "- threads: $threads"
  echo "- commit: $(GIT_OPTIONAL_LOCKS=0 git -C "$root" describe --always --dirty 2>/dev/null || echo unknown)"
  for section in "$sections"/*.txt; do
    [ -e "$section" ] || continue
    title=$(basename "$section" .txt)
    title=${title#*-}
    echo
    if [ "$title" = replay ]; then
      echo "## replay (bench/replay_bench.sh)"
    else
      echo "## $title"
    fi
    echo
    echo '```text'
    cat "$section"
    echo '```'
  done
} >"$tmp"
chmod 644 "$tmp"
mv "$tmp" "$doc"
echo "wrote $doc" >&2
