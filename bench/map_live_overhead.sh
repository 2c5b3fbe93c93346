#!/bin/bash
# Tracking cost of the live Gaussian-splat map (issue 21, docs/map.md): `dkvins run` on DATASET
# with the shipped stereo_imu.yaml (off), the same file plus `map: {enabled: true}` (on: the
# mapper under SCHED_IDLE) and plus `idle_priority: false` (nice10: the mapper at nice 10, as
# before), REPEAT times each, interleaved. Prints per run the median per-frame tracking and total
# times from stats.json, the process CPU time, the wall time, the mapper's steps during the run
# and the 1-minute load average before the run.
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
{ cat "$out/on.yaml"; printf '  idle_priority: false\n'; } > "$out/nice10.yaml"
printf '%-6s %-3s %12s %12s %10s %8s %6s %5s\n' variant run tracking_ms total_ms cpu_s wall_s steps load
for i in $(seq 1 "$repeat"); do
  for v in off on nice10; do
    load=$(cut -d' ' -f1 /proc/loadavg)
    /usr/bin/time -f '%U %S %e' -o "$out/$v$i.time" "$dk" --quiet run --dataset "$dataset" --config "$out/$v.yaml" \
      --out "$out/$v$i" --overwrite > "$out/$v$i.log" 2>&1
    python3 - "$out/$v$i" "$out/$v$i.time" "$v" "$i" "$load" <<'PY'
import json, os, sys
s = json.load(open(os.path.join(sys.argv[1], "stats.json")))["timing"]
u, sy, e = map(float, open(sys.argv[2]).read().split()[-3:])
live = os.path.join(sys.argv[1], "map_live.json")
steps = json.load(open(live))["iterations_during_run"] if os.path.exists(live) else 0
print(f"{sys.argv[3]:<6} {sys.argv[4]:<3} {s['tracking']['median_ms']:12.2f} {s['total_per_frame']['median_ms']:12.2f} "
      f"{u + sy:10.1f} {e:8.1f} {steps:6d} {sys.argv[5]:>5}")
PY
  done
done | tee "$out/rows.txt"
# Medians per variant over the rounds, and each map variant's tracking median against off's.
python3 - "$out/rows.txt" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith("variant")]
med = {v: [statistics.median(float(r[k]) for r in rows if r[0] == v) for k in (2, 3)] for v in ("off", "on", "nice10")}
for v, (t, tot) in med.items():
    print(f"median {v:<6} tracking {t:8.2f} ms ({100 * (t / med['off'][0] - 1):+5.1f} %)  total {tot:8.2f} ms")
PY
