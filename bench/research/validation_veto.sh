#!/usr/bin/env bash
# The validation veto of a rule chosen on the tuning sets (doc/decisions/tuning-sets.md):
# both validation sets with the network, with the fallback and alone,
# and each ablation model alone (the four retrained in models/ablations/ and the
# shipped weights exported with each switch off), under the options given, then
# each run's right answers per overlap band, claims and wrong claims. Validation
# only vetoes: run it with and without the options (B) and compare the folders
# with bench/research/veto_summary.py B_OUT OUT.
# usage: validation_veto.sh DATA OUT [cmhanet_bench options...]
# shellcheck source=bench/research/rule_run_args.sh
. "$(dirname "$0")/rule_run_args.sh"
# The shipped weights with a switch off at inference, made once and shared by every run.
exported="$root/bench/results/at-inference"
"$root/bench/export_at_inference.sh" "$exported"
models=("$root/models/cmhanet.pt" "$root/models/ablations/"*.pt "$exported/"*.pt)
for set in "redkitchen-val 7scenes-redkitchen" "tum-fr3-cabinet-val tum-fr3-cabinet"; do
  read -r name frames <<<"$set"
  common=(--frames "$data/$frames" --pairs "$data/pairs/$name.txt" --threads 2 --method cmhanet "$@")
  "$bin/cmhanet_bench" "${common[@]}" --json "$out/$name.fallback.json" >"$out/$name.fallback.log" 2>&1
  for model in "${models[@]}"; do
    run="$name.$(basename "$model" .pt)"
    "$bin/cmhanet_bench" "${common[@]}" --model "$model" --classical-fallback false --json "$out/$run.json" >"$out/$run.log" 2>&1
  done
done
/usr/bin/python3 "$root/bench/research/veto_summary.py" "$out"
