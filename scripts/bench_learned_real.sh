#!/usr/bin/env bash
# VIO per front-end on the real EuRoC slice (../shared/data/euroc_v101_micro: 95 stereo frames of
# V1_01, the MAV nearly at rest): SE3 ATE against the OpenVINS ground-truth rows of the slice,
# median tracking (front-end) ms per stereo frame, peak memory. Deterministic runs (one thread);
# THREADED=1 runs with the configs' threads instead (for timing).
# Usage: [THREADED=1] scripts/bench_learned_real.sh [BUILD] [OUT] [CONFIGS...]   (configs: names under configs/euroc)
set -u
cd "$(dirname "$0")/.."
B=${1:-build}/dkvins
S=${2:-/tmp/dkvins_learned_real}
shift 2 2>/dev/null || shift $#
configs=("$@")
[ ${#configs[@]} -eq 0 ] && configs=(stereo_imu stereo_imu_xfeat stereo_imu_xfeat_lightglue stereo_imu_aliked)
data=../shared/data/euroc_v101_micro
gt=$data/mav0/state_groundtruth_estimate0/groundtruth_openvins.csv
if [ ! -f "$gt" ]; then
  echo "bench_learned_real: $gt not found (../shared/data is needed)" >&2
  exit 2
fi
mkdir -p "$S"
det=--deterministic
[ "${THREADED:-0}" = 1 ] && det=""
printf "| config | exit | ATE rmse (m) | poses | resets | tracking ms/frame (median) | total ms/frame (median) | peak MiB |\n|---|---|---|---|---|---|---|---|\n"
for c in "${configs[@]}"; do
  out="$S/$c"
  "$B" run --dataset "$data" --config "configs/euroc/$c.yaml" --out "$out" $det --no-progress --overwrite \
    > "$out.log" 2>&1
  rc=$?
  read -r ate n <<<"$("$B" eval --est "$out/trajectory.tum" --gt "$gt" 2>/dev/null | awk '$1 == "ATE" { print $2, $8; exit }')"
  /usr/bin/python3 - "$out/stats.json" "$c" "$rc" "${ate:-n/a}" "${n:-?}" <<'PY'
import json, sys
path, c, rc, ate, n = sys.argv[1:]
try:
    s = json.load(open(path))
    t = s["timing"]
    print(f"| {c} | {rc} | {ate} | {n} | {s['resets']} | {t['tracking']['median_ms']:.1f} | "
          f"{t['total_per_frame']['median_ms']:.1f} | {s['peak_memory_mib']:.0f} |")
except (OSError, KeyError, ValueError) as e:
    print(f"| {c} | {rc} | run failed ({e}); see {path.rsplit('/', 1)[0]}.log | | | | | |")
PY
done
