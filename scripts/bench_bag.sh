#!/usr/bin/env bash
# Memory and speed of reading a large ROS bag (target: a 2 GB bag read in under 300 MB peak).
# Usage: scripts/bench_bag.sh [GiB, default 1.5] [compression none|bz2|lz4, default lz4]
# Renders a 10 s simulated EuRoC sequence (cached in $BUILD_DIR/bench_data), writes it N times
# over (shifted in time) into /tmp/dkvins_bench_bag/big_<compression>.bag with python3-rosbag,
# then reports `dkvins bag info`, `dkvins bag check` (every frame decoded, as `dkvins run` reads
# them) and a 20 s `dkvins run` on the bag, each with /usr/bin/time's peak RSS. The bag is removed
# at the end unless KEEP_BAG=1.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${BUILD_DIR:-build}
gib=${1:-1.5}
comp=${2:-lz4}
dk="./$dir/dkvins"
[ -x "$dk" ] || { echo "bench_bag: build $dk first (scripts/build.sh)"; exit 1; }
/usr/bin/python3 -c "import rosbag" 2>/dev/null || { echo "bench_bag: python3-rosbag missing (scripts/install_deps.sh)"; exit 1; }
seq="$dir/bench_data/bag_easy_seed1_d10"
[ -f "$seq/mav0/cam0/data.csv" ] || "$dk" sim --out "$seq" --trajectory easy --duration 10 --seed 1 --quiet
out=/tmp/dkvins_bench_bag
mkdir -p "$out"
bag="$out/big_$comp.bag"
# 10 s of 752x480 stereo at 20 Hz is ~145 MB of raw images.
repeat=$(/usr/bin/python3 -c "import math; print(max(1, math.ceil($gib * 2**30 / 145e6)))")
echo "bench_bag: writing $bag ($repeat x 10 s, $comp)"
/usr/bin/time -f "  python3-rosbag wrote it in %e s" /usr/bin/python3 tools/euroc_to_rosbag.py "$seq" "$bag" \
  --compression "$comp" --repeat "$repeat"
ls -l "$bag" | awk '{printf "  size: %.2f GiB\n", $5 / 2^30}'
measure() {  # measure LABEL cmd...
  local log="$out/time.log"
  /usr/bin/time -v -o "$log" "${@:2}" > "$out/stdout.log" 2>&1 || { cat "$out/stdout.log"; exit 1; }
  awk -v l="$1" '/Maximum resident/ {rss=$6} /Elapsed/ {el=$8} /User time/ {u=$4} END {printf "%s: peak RSS %.1f MiB, wall %s, user %.1f s\n", l, rss/1024, el, u}' "$log"
}
measure "bag info " "$dk" bag info "$bag"
head -12 "$out/stdout.log"
measure "bag check" "$dk" bag check "$bag"
cat "$out/stdout.log"
measure "run 20 s " "$dk" run --dataset "$bag" --config configs/euroc/stereo_imu.yaml --out "$out/run" --overwrite \
  --until 20 --no-progress
grep -E "frames|peak memory" "$out/stdout.log" || true
[ "${KEEP_BAG:-0}" = 1 ] || rm -f "$bag"
