#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan+UBSan, build-fuzz/) and runs each for N seconds.
# Usage: scripts/fuzz.sh [seconds per target, default 60] [target ...]
# Seeds are generated from the repo configs and ../shared (not committed); the corpus grows in
# BUILD/corpus/<target>, crashes land in BUILD/artifacts/<target>/; the inputs in
# fuzz/regressions/<target>/ (once crashes, now fixed) are replayed first. Exit 1 if any target failed.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
shift || true
build=${DKVINS_FUZZ_BUILD_DIR:-build-fuzz}
shared=${DKVINS_SHARED_DIR:-../shared}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(system_config sensor_yaml euroc_csv trajectory feature_tracks rosbag cdr uzhfpv png)
  [ -f src/loop/vocabulary_io.cpp ] && targets+=(vocabulary)
  [ -f src/loop/map_io.cpp ] && targets+=(map)
fi

export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=true CCACHE_COMPRESS=true
mkdir -p "$build"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer" \
  -DDKVINS_BUILD_FUZZERS=ON -DDKVINS_BUILD_TESTS=OFF -DDKVINS_BUILD_BENCH=OFF -DDKVINS_WERROR=OFF > "$build/cmake.log"
extra=()
[[ " ${targets[*]} " == *" vocabulary "* ]] && extra+=(fuzz_vocabulary_seed)
[[ " ${targets[*]} " == *" map "* ]] && extra+=(fuzz_map_seed)
ninja -C "$build" -j "${DKVINS_JOBS:-2}" $(printf 'fuzz_%s ' "${targets[@]}") "${extra[@]}"

# ---- seeds ----
seed() {  # seed TARGET NAME [PREFIX_BYTE] < content
  local d="$build/seeds/$1"; mkdir -p "$d"
  if [ -n "${3:-}" ]; then { printf "\\x$3"; cat; } > "$d/$2"; else cat > "$d/$2"; fi
}
for f in configs/*/*.yaml; do seed system_config "$(basename "$f")" < "$f"; done
m=$shared/data/euroc_v101_micro/mav0
if [ -d "$m" ]; then
  for s in cam0 cam1 imu0; do seed sensor_yaml "$s.yaml" < "$m/$s/sensor.yaml"; done
  head -40 "$m/cam0/data.csv" | seed euroc_csv cam0.csv 00
  head -60 "$m/imu0/data.csv" | seed euroc_csv imu0.csv 01
  head -20 "$m/state_groundtruth_estimate0/groundtruth_openvins.csv" | seed euroc_csv gt.csv 02
  head -20 "$m/state_groundtruth_estimate0/groundtruth_openvins.csv" | seed trajectory gt.csv
fi
# UZH-FPV tables (what `dkvins sim --layout uzhfpv` writes): byte 0-3 picks left, right, imu, groundtruth.
printf '# id timestamp image_name\n0 1.000000000 img/image_0_0.png\n1 1.050000000 img/image_0_1.png\n' | seed uzhfpv left.txt 00
printf '# id timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z\n0 0.995 0.01 -0.02 0.03 0.1 0.2 9.8\n1 1.000 0.01 -0.02 0.03 0.1 0.2 9.8\n' | seed uzhfpv imu.txt 02
printf '# id timestamp tx ty tz qx qy qz qw\n0 1.0 1 2 3 0 0 0 1\n1 1.005 1 2 3 0 0 0.7071 0.7071\n' | seed uzhfpv gt.txt 03
for f in "$shared"/data/eval_reference/*.txt "$shared"/data/eval_reference/*.csv "$shared"/data/euroc_groundtruth/V1_01_easy.*; do
  [ -f "$f" ] && head -30 "$f" | seed trajectory "$(basename "$f")"
done
for f in "$shared"/data/euroc_v101_eqvio_30s/*.csv; do
  [ -f "$f" ] && head -300 "$f" | seed feature_tracks "$(basename "$f")"
done
printf '#timestamp [ns],id,u0,v0,x0,y0,has_right,u1,v1,x1,y1,track_length\n1,1,10,20,0.1,0.2,1,5,20,0.05,0.2,1\n1,2,30,40,0.3,0.4,0,0,0,0,0,2\n2,1,11,21,0.11,0.21,1,6,21,0.06,0.21,2\n' | seed feature_tracks sim_features.csv

# rosbag: tiny bags (8x6 stereo, 6 IMU samples) in each compression, written by python3-rosbag.
if /usr/bin/python3 -c "import rosbag, PIL" 2>/dev/null; then
  tiny="$build/seeds/rosbag_seq"
  /usr/bin/python3 - "$tiny" <<'PY'
import os, sys
from PIL import Image
root = sys.argv[1]
for c in ('cam0', 'cam1'):
    os.makedirs(os.path.join(root, 'mav0', c, 'data'), exist_ok=True)
    with open(os.path.join(root, 'mav0', c, 'data.csv'), 'w') as f:
        for i, t in enumerate((1000000000, 1050000000)):
            Image.frombytes('L', (8, 6), bytes((i * 7 + k) % 256 for k in range(48))).save(
                os.path.join(root, 'mav0', c, 'data', '%d.png' % t))
            f.write('%d,%d.png\n' % (t, t))
os.makedirs(os.path.join(root, 'mav0', 'imu0'), exist_ok=True)
with open(os.path.join(root, 'mav0', 'imu0', 'data.csv'), 'w') as f:
    for i in range(6):
        f.write('%d,0.1,0.2,0.3,9.8,0.0,%d\n' % (1000000000 + i * 10000000, i))
PY
  mkdir -p "$build/seeds/rosbag"
  for c in none bz2 lz4; do
    /usr/bin/python3 tools/euroc_to_rosbag.py "$tiny" "$build/seeds/rosbag/tiny_$c.bag" --compression $c --chunk-kib 1 > /dev/null
  done
  /usr/bin/python3 tools/euroc_to_rosbag.py "$tiny" "$build/seeds/rosbag/tiny_png.bag" --encoding png > /dev/null
  mkdir -p "$build/seeds/png"
  cp "$tiny"/mav0/cam0/data/*.png "$build/seeds/png/"  # 8-bit grey PNGs (io/png_grey.h's fast path)
  /usr/bin/python3 -c "
import sys
from PIL import Image
Image.frombytes('L', (17, 9), bytes((3 * k * k) % 256 for k in range(153))).save(sys.argv[1] + '/grey17x9.png')
Image.frombytes('RGB', (4, 3), bytes(range(36))).save(sys.argv[1] + '/rgb4x3.png')" "$build/seeds/png"
fi

if [ -x "$build/fuzz/fuzz_map_seed" ]; then
  mkdir -p "$build/seeds/map" && "$build/fuzz/fuzz_map_seed" "$build/seeds/map/tiny.map"
fi
if [ -x "$build/fuzz/fuzz_vocabulary_seed" ]; then
  mkdir -p "$build/seeds/vocabulary" && "$build/fuzz/fuzz_vocabulary_seed" "$build/seeds/vocabulary/tiny.voc"
fi

# ---- run ----
# One target per core at a time (each libFuzzer process is single-threaded); the summary lines are
# printed in the targets' order once all have run.
fuzz_one() {  # fuzz_one TARGET: writes $build/result_TARGET (summary lines) and exits 1 on a failure
  local t=$1 corpus="$build/corpus/$1" art="$build/artifacts/$1/" log="$build/fuzz_$1.log" out="$build/result_$1"
  local failed=0
  mkdir -p "$corpus" "$art" "$build/seeds/$t"
  : > "$out"
  # Inputs that once failed (fuzz/regressions/<target>/) are replayed first, each must pass.
  if [ -d "fuzz/regressions/$t" ]; then
    if ! "$build/fuzz/fuzz_$t" fuzz/regressions/"$t"/* > "$build/replay_$t.log" 2>&1; then
      echo "fuzz_$t: a regression input of fuzz/regressions/$t fails again:" >> "$out"
      grep -a -m5 -E 'ERROR|SUMMARY|runtime error|Running' "$build/replay_$t.log" >> "$out" || true
      failed=1
    else
      echo "fuzz_$t: $(ls fuzz/regressions/$t | wc -l) regression input(s) replayed, all pass" >> "$out"
    fi
  fi
  local max_len=8192
  [ "$t" = rosbag ] && max_len=32768  # a bag's header record alone is 4 KiB, message definitions a few more
  set +e
  "$build/fuzz/fuzz_$t" "$corpus" "$build/seeds/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
    -max_len=$max_len -print_final_stats=1 -artifact_prefix="$art" > "$log" 2>&1
  local rc=$?
  set -e
  local runs cov crashes
  runs=$(grep -ao 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
  cov=$(grep -ao 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo '?')
  crashes=$(find "$art" -type f | wc -l)
  echo "fuzz_$t: ${secs} s, $runs executions, coverage $cov edges, exit $rc, $crashes artifact(s)" >> "$out"
  if [ $rc -ne 0 ] || [ "$crashes" -ne 0 ]; then
    failed=1
    grep -a -m5 -E 'ERROR|SUMMARY|runtime error' "$log" >> "$out" || true
  fi
  return $failed
}
jobs_max=${DKVINS_JOBS:-$(nproc)}
status=0
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge "$jobs_max" ]; then
    wait -n || status=1
    running=$((running - 1))
  fi
  fuzz_one "$t" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do
  wait -n || status=1
  running=$((running - 1))
done
summary="$build/fuzz_summary.txt"
for t in "${targets[@]}"; do cat "$build/result_$t"; done | tee "$summary"
exit $status
