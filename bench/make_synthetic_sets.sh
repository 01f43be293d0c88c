#!/usr/bin/env bash
# The four synthetic-view sets `make bench` reports beside the validation sets:
# real training frames (never validation ones) paired with their own depth
# re-rendered from an orbiting camera, native and through another lens and
# sensor (bench/make_synthetic_views.py). The kind of pair that checks build
# from other sensors' frames, made here from frames that may be tuned on.
# usage: make_synthetic_sets.sh DATA OUT   (writes OUT/<set>/; a set already there is
# kept only when it was made by the same generator code with the same arguments)
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
data=$1
out=$2
# shellcheck source=bench/generated_sets.sh
. "$root/bench/generated_sets.sh"
# What a set depends on: the generator, the renderer and frame loader it imports,
# and its arguments. A set made before any of them changed is made again, so that
# `make bench` never measures views an older renderer drew.
sources="$root/bench/make_synthetic_views.py $root/training/sensors.py $root/training/data.py"
make_set() {  # name, frames folder, extra arguments
  local name=$1 frames=$2
  shift 2
  generated_set "$out/$name" "$sources" "$root/scripts/with_ros.sh" /usr/bin/python3 \
    "$root/bench/make_synthetic_views.py" --frames "$frames" --out "$out/$name" "$@"
}
rk=$data/7scenes-redkitchen
rpy=$data/tum-fr1-rpy
make_set rk "$rk" --sources 20,110,200,290,380,470,560,650 --seed 1 &
make_set rk-lens "$rk" --sources 65,155,245,335,425,515,605,695 --lens 520,half --noise realsense --seed 2 &
wait
make_set rpy "$rpy" --sources 10,50,90,130,170,210,250,290 --noise kinect --max-frame 100000 --seed 3 &
make_set rpy-lens "$rpy" --sources 30,70,110,150,190,230,270,330 --lens 600 --noise tof --max-frame 100000 --seed 4 &
wait
