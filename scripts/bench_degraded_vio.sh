#!/usr/bin/env bash
# The degraded-case table of issue 16: each shipped stereo+IMU config (KLT and the learned
# front-ends) on simulated sequences that separate front-ends, deterministic runs; one Markdown
# row per (case, config): ATE RMSE (SE3), resets, front-end and total wall ms per frame (means), the
# split of the front-end's time, CPU ms per frame (user + system of the whole process / frames,
# model loading included), peak memory.
#   scripts/bench_degraded_vio.sh [--build DIR] [--out DIR] [--duration S] [--cases a,b] [--configs a.yaml,b.yaml]
#                                 [--resume]
# Cases (dkvins sim, seed 1): clean (easy), fast_blur (aggressive, 20 ms motion blur), low_light
# (easy, gain 0.3, shot and read noise), exposure_jumps (easy, gain steps of 2-3.2x every 2 s),
# low_texture (easy in the low-texture room: nearly uniform walls, floor and ceiling, textured
# boxes); exposure (easy, smoothly varying gain) on request. Sequences are rendered once into
# OUT/sim/ and reused. A config may carry frontend overrides, CONFIG.yaml:key=value:key=value
# (written to OUT/configs/). Each row is kept in OUT/rows/; --resume skips the runs that have one.
# Prints the table (case order x config order) and writes OUT/table.md.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build OUT=/tmp/dkvins_degraded DURATION=40 CASES=clean,fast_blur,low_light,exposure_jumps,low_texture RESUME=0
CONFIGS=stereo_imu.yaml,stereo_imu_xfeat.yaml,stereo_imu_xfeat_lightglue.yaml,stereo_imu_aliked_t16.yaml
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --duration) DURATION=$2; shift 2 ;;
    --cases) CASES=$2; shift 2 ;;
    --configs) CONFIGS=$2; shift 2 ;;
    --resume) RESUME=1; shift ;;
    *) echo "bench_degraded_vio.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
BIN=$BUILD/dkvins
[[ -x "$BIN" ]] || { echo "bench_degraded_vio.sh: $BIN not found: run scripts/build.sh first" >&2; exit 1; }
mkdir -p "$OUT/sim" "$OUT/runs" "$OUT/rows" "$OUT/configs"

sim_args() {
  case "$1" in
    clean) echo "--trajectory easy" ;;
    fast_blur) echo "--trajectory aggressive --blur 20 --blur-samples 6" ;;
    low_light) echo "--trajectory easy --low-light --low-light-gain 0.3" ;;
    exposure_jumps) echo "--trajectory easy --exposure-jumps" ;;
    exposure) echo "--trajectory easy --exposure-changes" ;;
    low_texture) echo "--trajectory easy --scene low_texture" ;;
    *) echo "bench_degraded_vio.sh: unknown case '$1'" >&2; exit 2 ;;
  esac
}

config_file() {  # config_file NAME[:key=value...] -> the YAML to run (overrides go under frontend:)
  local name=${1%%:*} file
  [[ $1 == *:* ]] || { echo "configs/euroc/$name"; return; }
  file="$OUT/configs/$(echo "$1" | tr ':=/' '_-_')"
  local extra="" kv
  IFS=: read -ra kvs <<< "${1#*:}"
  for kv in "${kvs[@]}"; do extra+="  ${kv%%=*}: ${kv#*=}\n"; done
  # Drop the keys being overridden, then add them right after 'frontend:'.
  local drop
  drop=$(for kv in "${kvs[@]}"; do printf '%s|' "${kv%%=*}"; done)
  grep -Ev "^  (${drop%|}):" "configs/euroc/$name" | sed "s/^frontend:\$/frontend:\n${extra%\\n}/" > "$file"
  echo "$file"
}

row() {  # row CASE CONFIG
  local case=$1 cfg=$2 seq="$OUT/sim/$1" tag
  tag=$(echo "$2" | tr ':=/' '_-_'); tag=${tag%.yaml}
  local run="$OUT/runs/${case}_$tag" conf
  local gt="$seq/mav0/state_groundtruth_estimate0/data.csv" rc=0
  conf=$(config_file "$cfg")
  /usr/bin/time -o "$run.time" -f "%M %U %S" "$BIN" run --dataset "$seq" --config "$conf" --out "$run" \
    --deterministic --no-progress --overwrite > "$run.log" 2>&1 || rc=$?
  local ate="n/a"
  if [[ $rc == 0 ]]; then
    ate=$("$BIN" eval --est "$run/trajectory.tum" --gt "$gt" 2>/dev/null | awk '$1 == "ATE" { print $2; exit }')
  fi
  python3 - "$case" "$cfg" "$run/stats.json" "$ate" "$rc" "$(tail -1 "$run.time" 2>/dev/null || echo 0 0 0)" <<'PY'
import json, sys
case, cfg, stats, ate, rc, usage = sys.argv[1:]
peak_kb, user_s, sys_s = (usage.split() + ["0", "0", "0"])[:3]
try:
    s = json.load(open(stats))
except (OSError, ValueError):
    print(f"| {case} | {cfg} | failed (exit {rc}) | | | | | | |"); sys.exit()
t = s["timing"]
mean = lambda k: t[k]["mean_ms"] if k in t else 0.0
split = (f"{mean('frontend_extract'):.1f} / {mean('frontend_match'):.1f} / {mean('frontend_geometry'):.1f}"
         if "frontend_extract" in t else "-")
ate_cm = f"{float(ate) * 100:.2f}" if ate not in ("", "n/a") else "n/a"
print(f"| {case} | {cfg} | {ate_cm} | {s['resets']} | {mean('tracking'):.1f} | {split} | "
      f"{mean('total_per_frame'):.1f} | {1000 * (float(user_s) + float(sys_s)) / max(1, s['frames']):.1f} | "
      f"{int(peak_kb) / 1024:.0f} |")
PY
}

header() {
  echo "| case | config | ATE cm | resets | front-end ms | extract / match / geometry ms | total ms | CPU ms | peak MiB |"
  echo "|---|---|---|---|---|---|---|---|---|"
}
header
for case in ${CASES//,/ }; do
  if [[ ! -f "$OUT/sim/$case/mav0/cam0/data.csv" ]]; then
    # shellcheck disable=SC2046
    "$BIN" sim --out "$OUT/sim/$case" --duration "$DURATION" --quiet $(sim_args "$case") > "$OUT/sim/$case.log" 2>&1
  fi
  for cfg in ${CONFIGS//,/ }; do
    r="$OUT/rows/${case}__$(echo "$cfg" | tr ':=/' '_-_').md"
    [[ $RESUME == 1 && -s "$r" ]] || row "$case" "$cfg" > "$r"
    cat "$r"
  done
done
{
  header
  for case in ${CASES//,/ }; do
    for cfg in ${CONFIGS//,/ }; do cat "$OUT/rows/${case}__$(echo "$cfg" | tr ':=/' '_-_').md"; done
  done
} > "$OUT/table.md"
echo "wrote $OUT/table.md ($DURATION s sequences, $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $(nproc) CPUs)"
