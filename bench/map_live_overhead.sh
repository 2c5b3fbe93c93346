#!/bin/bash
# Tracking cost of the live Gaussian-splat map (issue 21, docs/map.md): `dkvins run` on DATASET
# with the shipped stereo_imu.yaml and with the same file plus `map: {enabled: true}`, REPEAT
# times each, interleaved. Prints per run the median per-frame tracking and total times from
# stats.json, the process CPU time and the wall time, then the medians per variant.
#   bash bench/map_live_overhead.sh DATASET [REPEAT=2] [OUT=/tmp/map_live_overhead]
set -euo pipefail
dataset=${1:?usage: map_live_overhead.sh DATASET [REPEAT] [OUT]}
repeat=${2:-2}
out=${3:-/tmp/map_live_overhead}
here=$(cd "$(dirname "$0")/.." && pwd)
dk=$here/build/dkvins
mkdir -p "$out"
cp "$here/configs/euroc/stereo_imu.yaml" "$out/off.yaml"
{ cat "$here/configs/euroc/stereo_imu.yaml"; printf '\nmap:\n  enabled: true\n'; } > "$out/on.yaml"
printf '%-4s %-3s %12s %12s %10s %8s\n' variant run tracking_ms total_ms cpu_s wall_s
for i in $(seq 1 "$repeat"); do
  for v in off on; do
    /usr/bin/time -f '%U %S %e' -o "$out/$v$i.time" "$dk" --quiet run --dataset "$dataset" --config "$out/$v.yaml" \
      --out "$out/$v$i" --overwrite > "$out/$v$i.log" 2>&1
    python3 - "$out/$v$i/stats.json" "$out/$v$i.time" "$v" "$i" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["timing"]
u, sy, e = map(float, open(sys.argv[2]).read().split()[-3:])
print(f"{sys.argv[3]:<4} {sys.argv[4]:<3} {s['tracking']['median_ms']:12.2f} {s['total_per_frame']['median_ms']:12.2f} {u + sy:10.1f} {e:8.1f}")
PY
  done
done
