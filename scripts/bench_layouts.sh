#!/usr/bin/env bash
# ATE of every simulated layout x camera model (issue 19): a 20 s `easy` sequence per seed, stereo+IMU,
# --deterministic, written as `dkvins sim --layout L --camera C` and run from that folder; the radtan
# (EuRoC 752x480 pinhole) run uses configs/euroc/stereo_imu.yaml, the fisheye ones (TUM-VI's 512x512
# lens) configs/sim/stereo_imu_fisheye.yaml. Prints one line per run: layout camera seed ATE[m] ratio-to-euroc-radtan.
# usage: scripts/bench_layouts.sh [OUT_DIR] [SEEDS...]   (default out/bench_layouts, seed 1)
# env: LAYOUTS (default "euroc tumvi uzhfpv rosbag"; the layouts hold the same sequence, so their ATEs agree),
#      CAMERAS (default "radtan kb4 ds eucm"; radtan first: it is the reference),
#      FISHEYE_CONFIG (default configs/sim/stereo_imu_fisheye.yaml), DKVINS (the binary).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${DKVINS:-$here/build/dkvins}
out=${1:-out/bench_layouts}
shift || true
seeds=${*:-1}
layouts=${LAYOUTS:-euroc tumvi uzhfpv rosbag}
cameras=${CAMERAS:-radtan kb4 ds eucm}
fisheye_config=${FISHEYE_CONFIG:-$here/configs/sim/stereo_imu_fisheye.yaml}
mkdir -p "$out"
printf '%-7s %-7s %-4s %-10s %s\n' layout camera seed ate_m vs_euroc_radtan
for seed in $seeds; do
  ref=""
  for cam in $cameras; do
    config=$fisheye_config
    [ "$cam" = radtan ] && config=$here/configs/euroc/stereo_imu.yaml
    for layout in $layouts; do
      seq=$out/seq_${layout}_${cam}_s$seed
      run=$out/run_${layout}_${cam}_s$seed
      [ -e "$seq/left_images.txt" ] || [ -e "$seq/mav0" ] || [ -e "$seq/sim.bag" ] ||
        nice -n 5 "$bin" sim --out "$seq" --layout "$layout" --camera "$cam" --trajectory easy --duration 20 --seed "$seed" --quiet >/dev/null
      # The rosbag layout: the bag with the Kalibr files written beside it.
      dataset=("--dataset" "$seq")
      [ "$layout" = rosbag ] && dataset=("--dataset" "$seq/sim.bag" "--calib" "$seq/camchain.yaml" "--imu" "$seq/imu.yaml")
      nice -n 5 "$bin" run "${dataset[@]}" --config "$config" --out "$run" --overwrite --deterministic --quiet >/dev/null
      # SE3-aligned ATE rmse with 6 decimals, against the sequence's ground truth (the same for every layout)
      gt=$out/seq_euroc_radtan_s$seed/mav0/state_groundtruth_estimate0/data.csv
      [ -e "$gt" ] || { echo "bench_layouts: $gt missing (LAYOUTS and CAMERAS must include euroc and radtan)" >&2; exit 2; }
      ate=$("$bin" eval --est "$run/trajectory.tum" --gt "$gt" |
            awk '$1 == "ATE" {print $2}')
      [ -z "$ref" ] && ref=$ate
      printf '%-7s %-7s %-4s %-10s %.2f\n' "$layout" "$cam" "$seed" "$ate" "$(echo "$ate / $ref" | bc -l)"
    done
  done
done
