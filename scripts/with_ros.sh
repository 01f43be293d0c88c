#!/usr/bin/env bash
# Runs a command with the built workspace sourced (messages, cmhanet_py) and the
# repository on PYTHONPATH (the training package).
set -eo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/build/ws/devel/setup.bash"
export PYTHONPATH="$root:$PYTHONPATH"
cd "$root"
exec "$@"
