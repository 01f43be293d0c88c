#!/usr/bin/env bash
# `make fuzz`: builds the libFuzzer targets in test/fuzz with clang (address and
# undefined-behaviour sanitizers on) and runs each for FUZZ_SECONDS (default
# 120) from its seed corpus in test/fuzz/seeds/<target>; the corpus it grows
# stays in build/fuzz/. Prints the executions of each target; exits non-zero
# on a finding (the crashing input is left in build/fuzz/).
set -euo pipefail
export PATH=/usr/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh" fuzz
[ -d "$root/build/ws/devel/include/cmhanet_ros" ] || "$root/scripts/build.sh"
seconds=${FUZZ_SECONDS:-120}
out="$root/build/fuzz"
mkdir -p "$out"
flags=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
  -I"$root/include" -I"$root/build/ws/devel/include" -I/usr/include/opencv4 -I/usr/include/eigen3)
torch=(-D_GLIBCXX_USE_CXX11_ABI=1 -I/usr/include/torch/csrc/api/include)
echo "fuzz: building (log: build/fuzz/build.log)"
{
  clang++ "${flags[@]}" "$root/test/fuzz/fuzz_frame_conversion.cpp" "$root/src/ros/frame_conversion.cpp" \
    -o "$out/fuzz_frame_conversion" -lcv_bridge -lopencv_core -lopencv_imgproc -lroscpp_serialization -lrostime
  clang++ "${flags[@]}" "$root/test/fuzz/fuzz_compressed_image.cpp" "$root/src/ros/compressed_image.cpp" \
    "$root/src/core/image_codec.cpp" -o "$out/fuzz_compressed_image" -lcv_bridge -lopencv_core -lopencv_imgproc \
    -lopencv_imgcodecs -lroscpp_serialization -lrostime
  clang++ "${flags[@]}" "${torch[@]}" "$root/test/fuzz/fuzz_match_output.cpp" "$root/src/model/match_output.cpp" \
    -o "$out/fuzz_match_output" -ltorch -ltorch_cpu -lc10
} >"$out/build.log" 2>&1 || { tail -30 "$out/build.log"; exit 1; }
total=0
for target in fuzz_frame_conversion fuzz_compressed_image fuzz_match_output; do
  corpus="$out/corpus-$target"
  mkdir -p "$corpus"
  # OpenBLAS / OpenMP threads would only slow a one-input-at-a-time fuzzer down.
  OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 ASAN_OPTIONS=detect_leaks=1 "$out/$target" -max_total_time="$seconds" \
    -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 -artifact_prefix="$out/$target-" \
    "$corpus" "$root/test/fuzz/seeds/$target" >"$out/$target.log" 2>&1 || {
    tail -40 "$out/$target.log"
    echo "fuzz: $target found a problem (input in build/fuzz/)" >&2
    exit 1
  }
  runs=$(grep -o "stat::number_of_executed_units: *[0-9]*" "$out/$target.log" | grep -o "[0-9]*$")
  echo "fuzz: $target: $runs executions in ${seconds} s, no finding"
  total=$((total + runs))
done
echo "fuzz: $total executions in total"
