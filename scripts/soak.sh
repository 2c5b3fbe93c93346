#!/usr/bin/env bash
# Soak: the threaded pipeline on a 10-minute simulated sequence, memory sampled every second.
# Usage: scripts/soak.sh [duration_s=600] [out=build/soak]   (needs a built build/dkvins, or
# DKVINS_BUILD_DIR). Writes rss.csv, ate.csv, soak.png, summary.json (see tools/soak.py).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${DKVINS_BUILD_DIR:-build}
duration=${1:-600}
out=${2:-$build/soak}
[ -x "$build/dkvins" ] || { echo "soak: $build/dkvins not built (scripts/build.sh release)"; exit 2; }
/usr/bin/python3 tools/soak.py --dkvins "$build/dkvins" --config configs/euroc/stereo_imu.yaml --out "$out" \
  --duration "$duration" ${SOAK_ARGS:-}
