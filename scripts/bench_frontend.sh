#!/usr/bin/env bash
# Full front-end benchmark for the issue-8 closing note:
#   * real micro EuRoC slice (V1_01, 95 frames): clean, motion blur (two lengths / angles),
#     low light and sensor noise;
#   * simulated `easy` (rendered by `dkvins sim`): the same degradations, with VIO ATE;
#   * simulated `aggressive` and a blurred + low-light sequence (`--blur 8 --low-light`): VIO ATE.
# Writes OUT/<part>/{report.md,report.json,*.png} and OUT/summary.md (all tables, with timings).
#
# usage: scripts/bench_frontend.sh [BUILD_DIR] [OUT_DIR] [FRONTENDS]
#   BUILD_DIR  holds the dkvins and dkvins_bench_frontend binaries (default build)
#   OUT_DIR    default bench_frontend_out
#   FRONTENDS  comma-separated tracker names (default klt); unbuilt ones become error rows
# env: DURATION (s of each simulated sequence, default 15), SHARED (default ../shared),
#      CONFIG (default configs/euroc/stereo_imu.yaml), MAX_FRAMES (first N frames of every
#      sequence, default all), VIO_DEGRADED (1: VIO on every degraded copy of easy too, default;
#      0: VIO on the clean easy only, cheaper)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
OUT=${2:-bench_frontend_out}
FRONTENDS=${3:-klt}
DURATION=${DURATION:-15}
SHARED=${SHARED:-../shared}
CONFIG=${CONFIG:-configs/euroc/stereo_imu.yaml}
MAX_FRAMES=${MAX_FRAMES:--1}
VIO_DEGRADED=${VIO_DEGRADED:-1}
BIN="$BUILD/dkvins"
BENCH="$BUILD/dkvins_bench_frontend"
for b in "$BIN" "$BENCH"; do
  [[ -x "$b" ]] || { echo "error: $b not found (build the dkvins and dkvins_bench_frontend targets)" >&2; exit 1; }
done
[[ -f "$CONFIG" ]] || { echo "error: config $CONFIG not found" >&2; exit 1; }
mkdir -p "$OUT"

# Blur 9 px horizontal / vertical and 25 px diagonal, low light (dark gamma, 0.3 gain, shot and
# read noise), Gaussian noise sigma 8.
DEGRADE="blur=9,angle=0;blur=9,angle=90;blur=25,angle=45;gamma=2.2,gain=0.3,shot=1,read=2;noise=8"

timed() {  # timed NAME cmd...: runs cmd, appends its wall time to OUT/timings.txt
  local name=$1; shift
  local t0; t0=$(date +%s.%N)
  "$@"
  local t1; t1=$(date +%s.%N)
  printf "%-28s %8.1f s\n" "$name" "$(awk -v a="$t0" -v b="$t1" "BEGIN{print b-a}")" | tee -a "$OUT/timings.txt"
}
: > "$OUT/timings.txt"

simulate() {  # simulate NAME args...: renders once, reuses the folder afterwards
  local name=$1; shift
  if [[ ! -f "$OUT/sim/$name/mav0/cam0/data.csv" ]]; then
    timed "sim $name" "$BIN" sim --out "$OUT/sim/$name" --duration "$DURATION" --quiet "$@"
  fi
}

bench() {  # bench NAME DATASET args...
  local name=$1 dataset=$2; shift 2
  timed "bench $name" "$BENCH" --dataset "$dataset" --frontends "$FRONTENDS" --config "$CONFIG" \
    --max-frames "$MAX_FRAMES" --out "$OUT/$name" "$@" 2>"$OUT/$name.log"
}

if [[ -d "$SHARED/data/euroc_v101_micro" ]]; then
  bench real_micro "$SHARED/data/euroc_v101_micro" --degrade "$DEGRADE"
else
  echo "warning: $SHARED/data/euroc_v101_micro not found, real part skipped" >&2
fi
simulate easy --trajectory easy
simulate aggressive --trajectory aggressive
simulate easy_blur8_lowlight --trajectory easy --blur 8 --low-light
if [[ "$VIO_DEGRADED" == 1 ]]; then
  bench sim_easy "$OUT/sim/easy" --degrade "$DEGRADE" --vio
else
  bench sim_easy "$OUT/sim/easy" --degrade "$DEGRADE"
  bench sim_easy_vio "$OUT/sim/easy" --vio
fi
bench sim_aggressive "$OUT/sim/aggressive" --vio
bench sim_easy_blur8_lowlight "$OUT/sim/easy_blur8_lowlight" --vio

{
  echo "# Front-end benchmark summary"
  echo
  echo "Front-ends: $FRONTENDS; simulated sequences: $DURATION s; max frames $MAX_FRAMES; config $CONFIG;"
  echo "$(date -u +%FT%TZ);"
  echo "commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown); $(nproc) CPU(s)."
  for part in real_micro sim_easy sim_easy_vio sim_aggressive sim_easy_blur8_lowlight; do
    [[ -f "$OUT/$part/report.md" ]] || continue
    echo
    echo "## $part"
    echo
    # Demote the report's headings one level and point images into the part folder.
    sed -e 's/^# /### /; s/^## /#### /' -e "s#](\([a-z_]*\.png\))#]($part/\1)#" "$OUT/$part/report.md"
  done
  echo
  echo "## Wall times"
  echo
  echo '```'
  cat "$OUT/timings.txt"
  echo '```'
} > "$OUT/summary.md"
echo "wrote $OUT/summary.md"
