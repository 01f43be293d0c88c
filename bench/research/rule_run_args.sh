# shellcheck shell=bash disable=SC2034
# Sourced by the scripts that judge a rule (tuning_sets.sh, validation_veto.sh):
# the tools to run, and the DATA and OUT arguments taken off the caller's "$@", so
# that what is left there is the cmhanet_bench options under test.
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=${BIN:-$root/build/ws/devel/lib/cmhanet_ros}  # BIN: another build's tools (with LD_LIBRARY_PATH its libraries)
data=$1
out=$2
shift 2
mkdir -p "$out"
