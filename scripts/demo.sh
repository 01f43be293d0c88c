#!/usr/bin/env bash
# The main job for now: register the shipped 7-Scenes frames with the classical
# front end and print the errors against ground truth.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
bin="$root/build/ws/devel/lib/cmhanet_ros"
echo "Registering the shipped frames (test/data, 7-Scenes redkitchen 100-179) pair by pair:"
"$bin/cmhanet_bench" --frames "$root/test/data" --pairs "$root/test/data/pairs.txt" --verbose 2>/dev/null
