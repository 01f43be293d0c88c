# shellcheck shell=bash
# Sourced by the scripts that make benchmark sets from training frames
# (make_synthetic_sets.sh, research/tuning_sets.sh). A set already on disk is kept only when
# it was made by the same generator code with the same arguments: its folder holds
# generator.key, a hash of both. Without it a changed renderer or cropper would
# leave older sets in bench/results/ that every later run measures as new.

# generated_set DIR "SOURCE_FILES..." COMMAND ARGS...: runs COMMAND ARGS (which
# writes DIR/pairs.txt) unless DIR holds a set made by the same SOURCE_FILES and
# ARGS; the command's output is dropped.
generated_set() {
  local dir=$1 sources=$2
  shift 2
  local key
  # shellcheck disable=SC2086  # SOURCE_FILES is a list of paths without spaces
  key=$({ cat $sources; echo "$@"; } | sha256sum | cut -d' ' -f1)
  if [ -f "$dir/pairs.txt" ] && [ "$(cat "$dir/generator.key" 2>/dev/null)" = "$key" ]; then
    return 0
  fi
  rm -rf "${dir:?}"
  "$@" >/dev/null
  echo "$key" >"$dir/generator.key"
}
