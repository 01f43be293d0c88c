# The bench's sets, sourced by bench/run_bench.sh and bench/answers.sh:
#   bench_sets DATA   fills the array `sets` with "name frames pairs" entries.
# The validation sets: redkitchen 700-999 (the kitchen the network trained in,
# other frames) and TUM fr3 cabinet (another room and Kinect, never trained on);
# then synthetic second views of training frames (other lenses and sensors, exact
# ground truth: not validation, the kind of pair other sensors' checks use), and
# impostors, training frames that share no surface (every claim there is wrong).
bench_sets() {
  local data=$1 root
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  local synthetic="$root/bench/results/synthetic-views"
  "$root/bench/make_synthetic_sets.sh" "$data" "$synthetic" >&2
  sets=("redkitchen-val $data/7scenes-redkitchen $data/pairs/redkitchen-val.txt"
        "tum-fr3-cabinet-val $data/tum-fr3-cabinet $data/pairs/tum-fr3-cabinet-val.txt")
  local name
  for name in rk rk-lens rpy rpy-lens; do
    sets+=("synthetic-$name $synthetic/$name $synthetic/$name/pairs.txt")
  done
  sets+=("impostor-rk $data/7scenes-redkitchen $root/bench/pairs/redkitchen-train-impostors.txt"
         "impostor-rpy $data/tum-fr1-rpy $root/bench/pairs/tum-fr1-rpy-train-impostors.txt")
}
