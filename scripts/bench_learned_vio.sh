#!/usr/bin/env bash
# VIO ATE per front-end (KLT, XFeat+NN, XFeat+LighterGlue, ALIKED) on short simulated sequences:
# easy, aggressive, and easy with 8 ms motion blur + low light. Deterministic runs; prints one line
# per run with the SE3 ATE RMSE and the wall time. Usage: scripts/bench_learned_vio.sh [BUILD] [OUT] [SECONDS]
set -u
cd "$(dirname "$0")/.."
B=${1:-build}/dkvins
S=${2:-/tmp/dkvins_learned_vio}
D=${3:-8}
mkdir -p "$S"
[ -d "$S/easy" ] || "$B" sim --out "$S/easy" --trajectory easy --duration "$D" --quiet
[ -d "$S/aggressive" ] || "$B" sim --out "$S/aggressive" --trajectory aggressive --duration "$D" --quiet
[ -d "$S/blur_dark" ] || "$B" sim --out "$S/blur_dark" --trajectory easy --duration "$D" --blur 8 --low-light --quiet
run() {  # run SEQ CONFIG
  local seq=$1 cfg=$2 out="$S/out_$(basename "$1")_$(basename "$2" .yaml)"
  local t0=$SECONDS
  "$B" run --dataset "$seq" --config "configs/euroc/$cfg" --out "$out" --deterministic --no-progress --overwrite > "$out.log" 2>&1
  local rc=$?
  local ate
  ate=$("$B" eval --est "$out/trajectory.tum" --gt "$seq/mav0/state_groundtruth_estimate0/data.csv" 2>/dev/null |
        awk '$1 == "ATE" { print $2; exit }')
  printf "%-11s %-32s exit %d  ATE rmse %s m  wall %d s\n" "$(basename "$seq")" "$cfg" "$rc" "${ate:-n/a}" $((SECONDS - t0))
}
for seq in "$S/easy" "$S/aggressive" "$S/blur_dark"; do
  for cfg in stereo_imu.yaml stereo_imu_xfeat.yaml stereo_imu_xfeat_lightglue.yaml; do run "$seq" "$cfg"; done
done
run "$S/easy" stereo_imu_aliked.yaml
