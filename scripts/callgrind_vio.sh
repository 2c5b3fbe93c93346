#!/usr/bin/env bash
# Instruction counts per pipeline stage (valgrind --tool=callgrind, deterministic run): stable
# where wall time on a shared machine is not.
# Usage: scripts/callgrind_vio.sh DATASET [CONFIG] [MAX_FRAMES]   (defaults: configs/euroc/stereo_imu.yaml, 200)
#   e.g. build/dkvins sim --out /tmp/fs --features-only --landmarks 1800 --duration 8 --quiet
#        scripts/callgrind_vio.sh /tmp/fs
# Prints inclusive instructions (total and per frame) of the estimator's stages and the front-end.
# Debian's libhwy (pulled in by OpenCV's image codecs) executes rdtscp at load time, which valgrind
# 3.19 cannot decode: a copy with rdtscp replaced by rdtsc+nop (same length) is preloaded instead.
set -euo pipefail
cd "$(dirname "$0")/.."
dataset=${1:?usage: $0 DATASET [CONFIG] [MAX_FRAMES]}
config=${2:-configs/euroc/stereo_imu.yaml}
frames=${3:-200}
command -v valgrind >/dev/null || { echo "callgrind_vio: valgrind not installed (apt-get install valgrind)" >&2; exit 2; }
work=$(mktemp -d /tmp/dkvins_callgrind.XXXXXX)
hwy=$(ls /usr/lib/x86_64-linux-gnu/libhwy.so.1.* 2>/dev/null | head -1 || true)
if [ -n "$hwy" ]; then
  mkdir -p "$work/lib"
  python3 -c "import sys; b=open(sys.argv[1],'rb').read(); open(sys.argv[2],'wb').write(b.replace(b'\x0f\x01\xf9', b'\x0f\x31\x90'))" \
    "$hwy" "$work/lib/libhwy.so.1"
fi
# OMP_WAIT_POLICY set: the program then does not restart itself to set it (learned/omp_wait.h).
OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE} LD_LIBRARY_PATH="$work/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" valgrind --tool=callgrind \
  --callgrind-out-file="$work/callgrind.out" ./build/dkvins run --dataset "$dataset" --config "$config" \
  --deterministic --no-stream --max-frames "$frames" --out "$work/run" --quiet 2> "$work/valgrind.log"
n=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['frames'])" "$work/run/stats.json")
echo "callgrind_vio: $dataset, $config, $n frames (profile: $work/callgrind.out)"
callgrind_annotate --inclusive=yes "$work/callgrind.out" 2>/dev/null | python3 -c '
import re, sys
n = int(sys.argv[1])
stages = [("total", "PROGRAM TOTALS"), ("estimator", "Estimator::ProcessFrame("),
          ("  optimization (ceres)", "Estimator::Optimize()"), ("  marginalize oldest", "Estimator::MarginalizeOldest()"),
          ("  marginalize second newest", "Estimator::MarginalizeSecondNewest()"),
          ("  initialization", "Estimator::StepInitialization()"), ("front-end tracking", "Tracker::Track("),
          ("  KLT Track", "KltTracker::Track("), ("image loading", "EurocFrameSource::Next(")]
found = {}
for line in sys.stdin:
    m = re.match(r"\s*([\d,]+) \(", line)
    if not m: continue
    for name, key in stages:
        if key in line and name not in found: found[name] = int(m.group(1).replace(",", ""))
for name, _ in stages:
    if name in found: print(f"  {name:28s} {found[name]/1e9:9.2f} G instr  {found[name]/n/1e6:9.1f} M/frame")
' "$n"
