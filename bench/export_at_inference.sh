#!/usr/bin/env bash
# The shipped weights exported with each switch off at inference (the ablation
# rows "... off at inference" of `ABLATIONS=1 make bench` and of
# research/validation_veto.sh), made once into OUT and shared by every run that needs them.
# They are made again only when the weights or the training code that exports
# them changed: OUT/export.key holds a hash of both.
# usage: export_at_inference.sh OUT   (writes OUT/cmhanet-no-<switch>-at-inference.pt)
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
out=$1
switches=(image_branch aggregation_attention hybrid_attention)
key=$(cat "$root/models/cmhanet.pt" "$root"/training/*.py | sha256sum | cut -d' ' -f1)
if [ "$(cat "$out/export.key" 2>/dev/null)" = "$key" ]; then
  complete=1
  for switch in "${switches[@]}"; do [ -f "$out/cmhanet-no-$switch-at-inference.pt" ] || complete=0; done
  [ $complete = 1 ] && exit 0
fi
mkdir -p "$out"
rm -f "$out/export.key"
for switch in "${switches[@]}"; do
  "$root/scripts/with_ros.sh" /usr/bin/python3 -m training.export --checkpoint "$root/models/cmhanet.pt" \
    --out "$out/cmhanet-no-$switch-at-inference.pt" --set "model.$switch=false" >/dev/null
done
echo "$key" >"$out/export.key"
