#!/usr/bin/env bash
# Soak benchmark (bench/soak.py): bench/soak.sh [--minutes N] [--model]
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
[ -f "$root/build/test_frames.bag" ] || /usr/bin/python3 "$root/scripts/make_bag.py" --out "$root/build/test_frames.bag"
set +u
source "$root/build/ws/devel/setup.bash"
set -u
exec /usr/bin/python3 "$root/bench/soak.py" "$@"
