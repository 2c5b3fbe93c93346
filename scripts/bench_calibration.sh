#!/usr/bin/env bash
# Online calibration targets of issues 18 (sliding window) and 20 (MSCKF), on feature-level
# simulations (dkvins sim --features-only) and, when ../shared/data has it, the real V1_01
# feature-track slice with its camera stamps shifted. Prints two tables (case x back-end): td
# error (final and at 10 s), ATE against the same back-end's unshifted run with td off; cam0
# extrinsic error with the sensor.yaml perturbed by 2 deg / 3 cm, with every command it ran.
# Usage: [BUILD_DIR=build] [DURATION=20] [SEED=1] [BACKENDS="sliding_window msckf"]
#        scripts/bench_calibration.sh [--backend sliding_window|msckf] [OUT_DIR]
# (expects BUILD_DIR/dkvins built; nothing is asserted, the numbers are for the closing note.)
set -euo pipefail
cd "$(dirname "$0")/.."
dkvins="${BUILD_DIR:-build}/dkvins"
backends="${BACKENDS:-sliding_window msckf}"
if [ "${1:-}" = "--backend" ]; then
  case "${2:-}" in sliding_window | msckf) backends="$2" ;; *) echo "--backend: sliding_window or msckf" >&2; exit 2 ;; esac
  shift 2
fi
out="${1:-${BUILD_DIR:-build}/bench_calibration}"
duration="${DURATION:-20}"
seed="${SEED:-1}"
mkdir -p "$out"
log="$out/commands.txt"
: >"$log"
run() { echo "$*" >>"$log"; "$@" >>"$out/output.txt" 2>&1; }

# Config variants of configs/euroc/stereo_imu.yaml (and mono_imu.yaml for the real tracks), or
# of their _msckf versions for the filter.
config_of() {  # mode backend -> config name
  if [ "$2" = msckf ]; then echo "$1_msckf"; else echo "$1"; fi
}
variant() {  # config name, td on/off, extrinsics on/off -> path
  local f="$out/$1_td$2_ext$3.yaml"
  sed -e "/^  estimate_td:/d" -e "/^  estimate_extrinsics:/d" \
    -e "s/^estimator:/estimator:\n  estimate_td: $2\n  estimate_extrinsics: $3/" "configs/euroc/$1.yaml" >"$f"
  echo "$f"
}

sim() {  # trajectory shift_ms -> dataset dir
  local d="$out/sim_$1_shift$2"
  [ -d "$d/mav0" ] || run "$dkvins" sim --out "$d" --trajectory "$1" --duration "$duration" --seed "$seed" \
    --features-only --cam-time-shift-ms "$2" --quiet
  echo "$d"
}

vio() {  # dataset config name [dataset-for-gt]
  local o="$out/run_$3"
  run "$dkvins" run --dataset "$1" --config "$2" --out "$o" --overwrite --deterministic --quiet
  run "$dkvins" eval --est "$o/trajectory.tum" --gt "$4" --json "$o/eval.json"
  echo "$o"
}

# Perturbs cam0's T_BS in a copy of a dataset by 2 deg about (1,-1,0.5) and (2, -1.5, 1.58) cm.
perturb() {  # src dst
  rm -rf "$2"
  cp -r "$1" "$2"
  python3 - "$2/mav0/cam0/sensor.yaml" <<'PY'
import math, re, sys
p = sys.argv[1]
s = open(p).read()
m = re.search(r"T_BS:.*?data:\s*\[([^\]]*)\]", s, re.S)
v = [float(x) for x in m.group(1).replace("\n", " ").split(",")]
R = [v[0:3], v[4:7], v[8:11]]; t = [v[3], v[7], v[11]]
a = [1.0, -1.0, 0.5]; n = math.sqrt(sum(x * x for x in a)); a = [x / n for x in a]
th = 2.0 * math.pi / 180; c, s_ = math.cos(th), math.sin(th)
K = [[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]
K2 = [[sum(K[i][k] * K[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
D = [[(1 if i == j else 0) + s_ * K[i][j] + (1 - c) * K2[i][j] for j in range(3)] for i in range(3)]
dt = [0.02, -0.015, 0.0158]
R2 = [[sum(R[i][k] * D[k][j] for k in range(3)) for j in range(3)] for i in range(3)]  # T * dT
t2 = [t[i] + sum(R[i][k] * dt[k] for k in range(3)) for i in range(3)]
data = ", ".join(repr(x) for x in R2[0] + [t2[0]] + R2[1] + [t2[1]] + R2[2] + [t2[2]] + [0.0, 0.0, 0.0, 1.0])
s = s[:m.start(1)] + data + s[m.end(1):]
open(p, "w").write(s)
PY
}

rows="$out/rows.txt"
: >"$rows"
gt_of() { echo "$1/mav0/state_groundtruth_estimate0/data.csv"; }

for be in $backends; do
  # 1. Time offset: easy, camera stamps +20 ms and -15 ms (td truth -20 / +15 ms).
  base_cfg=$(variant "$(config_of stereo_imu "$be")" false false)
  td_cfg=$(variant "$(config_of stereo_imu "$be")" true false)
  d0=$(sim easy 0)
  b=$(vio "$d0" "$base_cfg" ${be}_easy_base "$(gt_of "$d0")")
  for shift in 20 -15; do
    d=$(sim easy "$shift")
    o=$(vio "$d" "$td_cfg" "${be}_easy_shift${shift}_td" "$(gt_of "$d")")
    o_off=$(vio "$d" "$base_cfg" "${be}_easy_shift${shift}_off" "$(gt_of "$d")")
    echo "$be td easy_shift${shift} $shift $b $o $o_off" >>"$rows"
  done
  o=$(vio "$d0" "$td_cfg" ${be}_easy_shift0_td "$(gt_of "$d0")")
  echo "$be td easy_shift0 0 $b $o $b" >>"$rows"

  # 2. Real tracks (V1_01, mono_imu): camera rows shifted by +20 ms.
  csv=../shared/data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv
  gt_real=../shared/data/euroc_groundtruth/V1_01_easy_original.txt
  if [ -f "$csv" ] && [ -f "$gt_real" ]; then
    [ -f "$out/eqvio_shift20.csv" ] || python3 - "$csv" "$out/eqvio_shift20.csv" <<'PY'
import sys
src, dst = sys.argv[1], sys.argv[2]
with open(src) as f, open(dst, "w") as g:
    header = f.readline(); g.write(header)
    cols = header.strip().split(","); it = cols.index("t_abs"); ir = cols.index("row_type")
    for line in f:
        c = line.rstrip("\n").split(",")
        if c[ir] == "vision_feature" and c[it]:
            c[it] = "%.9f" % (float(c[it]) + 0.020)
        g.write(",".join(c) + "\n")
PY
    mono_base=$(variant "$(config_of mono_imu "$be")" false false)
    mono_td=$(variant "$(config_of mono_imu "$be")" true false)
    rb=$(vio "$csv" "$mono_base" ${be}_real_base "$gt_real")
    r0=$(vio "$csv" "$mono_td" ${be}_real_shift0_td "$gt_real")
    r=$(vio "$out/eqvio_shift20.csv" "$mono_td" ${be}_real_shift20_td "$gt_real")
    roff=$(vio "$out/eqvio_shift20.csv" "$mono_base" ${be}_real_shift20_off "$gt_real")
    echo "$be real real_shift0 0 $rb $r0 $rb" >>"$rows"
    echo "$be real real_shift20 20 $rb $r $roff" >>"$rows"
  else
    echo "(real tracks not in ../shared/data: skipped)" >>"$out/output.txt"
  fi

  # 3. Extrinsics: cam0 perturbed, estimated vs fixed, on aggressive and easy.
  ext_cfg=$(variant "$(config_of stereo_imu "$be")" false true)
  for traj in aggressive easy; do
    d=$(sim "$traj" 0)
    p="$out/sim_${traj}_perturbed"
    [ -d "$p/mav0" ] || perturb "$d" "$p"
    o=$(vio "$p" "$ext_cfg" "${be}_${traj}_ext" "$(gt_of "$d")")
    f=$(vio "$p" "$base_cfg" "${be}_${traj}_ext_fixed" "$(gt_of "$d")")
    echo "$be ext $traj 0 $d $o $f" >>"$rows"
  done
done

python3 - "$rows" <<'PY'
import json, math, re, sys
def ate(o):
    j = json.load(open(o + "/eval.json"))
    j = j[0] if isinstance(j, list) else j
    return j["ate"]["rmse"] if "ate" in j else float("nan")
def calib(o): return json.load(open(o + "/stats.json")).get("calibration", {})
def td_at(o, s):
    h = calib(o).get("td_history", [])
    if not h: return float("nan")
    t0 = h[0][0]; v = [td for t, td in h if (t - t0) * 1e-9 <= s]
    return v[-1] if v else float("nan")
def T_of(path):
    s = open(path).read(); m = re.search(r"T_BS:.*?data:\s*\[([^\]]*)\]", s, re.S)
    v = [float(x) for x in m.group(1).replace("\n", " ").split(",")]; return v
def ext_err(T, G):
    R = [T[0:3], T[4:7], T[8:11]]; Q = [G[0:3], G[4:7], G[8:11]]
    tr = sum(R[k][i] * Q[k][i] for i in range(3) for k in range(3))
    ang = math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))
    dt = math.sqrt(sum((T[4 * i + 3] - G[4 * i + 3]) ** 2 for i in range(3)))
    return ang, dt
print("| case | back-end | truth td (ms) | td final (ms) | td at 10 s (ms) | ATE td on (m) | ATE td off (m) | ATE unshifted, off (m) | ratio |")
print("|---|---|---|---|---|---|---|---|---|")
ext_rows = []
for line in open(sys.argv[1]):
    be, kind, name, shift, base, on, off = line.split()
    if kind == "ext": ext_rows.append((be, name, base, on, off)); continue
    truth = -float(shift)
    c = calib(on)
    a_on, a_off, a_b = ate(on), ate(off), ate(base)
    print(f"| {name} | {be} | {truth:.1f} | {c.get('td_s', float('nan')) * 1e3:.2f} | {td_at(on, 10.0) * 1e3:.2f} | {a_on:.4f} | {a_off:.4f} | {a_b:.4f} | {a_on / a_b:.2f} |")
print()
print("| case | back-end | status | cam0 rot err (deg) | cam0 trans err (cm) | ATE estimated (m) | ATE fixed (m) | solves (msckf: frames) released / fixed |")
print("|---|---|---|---|---|---|---|---|")
for be, name, d, on, off in ext_rows:
    c = calib(on); G = T_of(d + "/mav0/cam0/sensor.yaml")
    ang, dt = ext_err(c["T_B_C"][0], G)
    print(f"| {name} | {be} | {c['extrinsics_status']} | {ang:.3f} | {dt * 100:.2f} | {ate(on):.4f} | {ate(off):.4f} | {c['solves_extrinsics_released']} / {c['solves_extrinsics_fixed']} |")
PY
echo
echo "commands: $log"
