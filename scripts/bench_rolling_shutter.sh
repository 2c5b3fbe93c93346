#!/usr/bin/env bash
# Rolling-shutter target of issue 18 (sliding window, or the MSCKF with CONFIG) on feature-level simulations (dkvins sim
# --features-only): a sequence with a 30 us line delay (LINE_DELAY_US) run with the line delay known
# (the sensor.yaml the simulator wrote says line_delay_s) and ignored (a copy whose sensor.yaml files
# lack it, so the estimator assumes a global shutter), against the same trajectory simulated with a
# global shutter; and the line delay with camera stamps shifted by +20 ms and td estimated (td and the
# row times compose). Prints one table with every command it ran.
# Usage: [BUILD_DIR=build] [DURATION=20] [SEED=1] [LINE_DELAY_US=30] [TRAJECTORIES="easy aggressive"]
#        [CONFIG=configs/euroc/stereo_imu.yaml (the MSCKF: configs/euroc/stereo_imu_msckf.yaml)]
#        scripts/bench_rolling_shutter.sh [OUT_DIR]
# (expects BUILD_DIR/dkvins built; nothing is asserted, the numbers are for the closing note.)
set -euo pipefail
cd "$(dirname "$0")/.."
dkvins="${BUILD_DIR:-build}/dkvins"
out="${1:-${BUILD_DIR:-build}/bench_rolling_shutter}"
duration="${DURATION:-20}"
seed="${SEED:-1}"
line_delay="${LINE_DELAY_US:-30}"
trajectories="${TRAJECTORIES:-easy aggressive}"
base_config="${CONFIG:-configs/euroc/stereo_imu.yaml}"
mkdir -p "$out"
log="$out/commands.txt"
: >"$log"
run() { echo "$*" >>"$log"; "$@" >>"$out/output.txt" 2>&1; }

config() {  # td on/off -> a variant of the base config
  local f="$out/$(basename "$base_config" .yaml)_td$1.yaml"
  sed -e "/^  estimate_td:/d" -e "s/^estimator:/estimator:\n  estimate_td: $1/" "$base_config" >"$f"
  echo "$f"
}
sim() {  # trajectory line_delay_us shift_ms -> dataset dir
  local d="$out/sim_$1_ld$2_shift$3"
  [ -d "$d/mav0" ] || run "$dkvins" sim --out "$d" --trajectory "$1" --duration "$duration" --seed "$seed" \
    --features-only --line-delay-us "$2" --cam-time-shift-ms "$3" --quiet
  echo "$d"
}
ignored() {  # dataset -> a copy whose sensor.yaml files have no line_delay_s (global shutter assumed)
  local d="$1_ignored"
  rm -rf "$d"
  cp -r "$1" "$d"
  echo "sed -i '/^line_delay_s:/d' $d/mav0/cam{0,1}/sensor.yaml" >>"$log"
  sed -i '/^line_delay_s:/d' "$d/mav0/cam0/sensor.yaml" "$d/mav0/cam1/sensor.yaml"
  echo "$d"
}
vio() {  # dataset config name gt-dataset -> run dir
  local o="$out/run_$3"
  run "$dkvins" run --dataset "$1" --config "$2" --out "$o" --overwrite --deterministic --quiet
  run "$dkvins" eval --est "$o/trajectory.tum" --gt "$4/mav0/state_groundtruth_estimate0/data.csv" --json "$o/eval.json"
  echo "$o"
}

rows="$out/rows.txt"
: >"$rows"
off=$(config false)
on=$(config true)
for traj in $trajectories; do
  g=$(sim "$traj" 0 0)
  r=$(sim "$traj" "$line_delay" 0)
  i=$(ignored "$r")
  s=$(sim "$traj" "$line_delay" 20)
  base=$(vio "$g" "$off" "${traj}_global" "$g")
  echo "$traj global_shutter 0 $base $base" >>"$rows"
  echo "$traj line_delay_known $line_delay $(vio "$r" "$off" "${traj}_known" "$r") $base" >>"$rows"
  echo "$traj line_delay_ignored $line_delay $(vio "$i" "$off" "${traj}_ignored" "$r") $base" >>"$rows"
  echo "$traj known+shift20ms_td $line_delay $(vio "$s" "$on" "${traj}_known_shift20_td" "$s") $base" >>"$rows"
done

python3 - "$rows" <<'PY'
import json, sys
def ate(o):
    j = json.load(open(o + "/eval.json")); j = j[0] if isinstance(j, list) else j
    return j["ate"]["rmse"]
def td(o): return json.load(open(o + "/stats.json")).get("calibration", {}).get("td_s", 0.0)
print("| trajectory | case | line delay (us) | td final (ms) | ATE (mm) | ATE / global shutter |")
print("|---|---|---|---|---|---|")
for line in open(sys.argv[1]):
    traj, case, ld, o, base = line.split()
    print(f"| {traj} | {case} | {ld} | {td(o) * 1e3:.2f} | {ate(o) * 1e3:.2f} | {ate(o) / ate(base):.2f} |")
PY
echo
echo "commands: $log"
