#!/usr/bin/env bash
# Loop-closure benchmark on the full simulated `loop` sequence (rendered once, cached):
# odometry vs loop-corrected ATE, loop precision/recall against the ground truth, query /
# verification / pose-graph times and peak memory, per config (median of REPEAT runs for times).
# Usage: [SKIP_RUNS=1] [BUILD_DIR=build] [DURATION=40] [REPEAT=3] [CONFIGS="stereo stereo_imu mono_imu"] scripts/bench_loop.sh
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${BUILD_DIR:-build}
duration=${DURATION:-40}
repeat=${REPEAT:-3}
configs=${CONFIGS:-"stereo stereo_imu mono_imu"}
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true CCACHE_COMPRESS=true
[ -f "$dir/build.ninja" ] || cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDKVINS_WERROR=ON >/dev/null
cmake --build "$dir" --target dkvins vocab_default >/dev/null
# the default vocabulary is built by the build (target vocab_default)
seq="$dir/bench_data/loop_${duration}s"
if [ ! -f "$seq/mav0/cam0/data.csv" ]; then
  mkdir -p "$dir/bench_data"
  "./$dir/dkvins" sim --out "$seq" --trajectory loop --duration "$duration" --seed 3 --quiet
fi
gt="$seq/mav0/state_groundtruth_estimate0/data.csv"
for c in $configs; do
  [ -n "${SKIP_RUNS:-}" ] && break  # only re-evaluate the outputs of an earlier call
  for r in $(seq 1 "$repeat"); do
    out="$dir/bench_loop/$c/run$r"
    mkdir -p "$out"
    "./$dir/dkvins" run --dataset "$seq" --config "configs/euroc/$c.yaml" --out "$out" --gt "$gt" --no-progress --overwrite \
      > "$out/report.txt" 2> "$out/log.txt"
  done
done
/usr/bin/python3 - "$dir" "$gt" "$repeat" $configs <<'PY'
import json, math, statistics, sys
import numpy as np
d, gt_path, repeat, configs = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
gt = np.array([[float(x) for x in l.split(',')[:8]] for l in open(gt_path) if not l.startswith('#')])
def gt_at(t):
    i = min(np.searchsorted(gt[:, 0], t), len(gt) - 1)
    return gt[i]
def ate(report, key):
    for l in open(report):
        if l.strip().startswith(key):
            return float(l.split('rmse')[1].split()[0])
    return float('nan')
print(f"| config | odometry ATE (m) | loop ATE (m) | ratio | loops | precision | recall | query ms (median/p99) | verify ms (median) | pose graph ms (median/max) | peak MiB |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for c in configs:
    rows = []
    for r in range(1, repeat + 1):
        out = f"{d}/bench_loop/{c}/run{r}"
        s = json.load(open(f"{out}/stats.json"))
        L = s.get("loop")
        if L is None:
            print(f"| {c} | loop closure not active (see {out}/log.txt) |"); break
        a0, a1 = ate(f"{out}/report.txt", "ATE (SE3"), ate(f"{out}/report.txt", "ATE loop")
        # Precision: accepted loops whose measured relative translation is within 10 cm of the truth.
        good = 0
        for l in L["loops"]:
            qc, qq = gt_at(l["t_candidate"]), gt_at(l["t_query"])
            # relative translation in the candidate's body frame (GT quaternion w x y z at cols 4-7)
            w, x, y, z = qc[4:8]
            R = np.array([[1-2*(y*y+z*z), 2*(x*y-w*z), 2*(x*z+w*y)], [2*(x*y+w*z), 1-2*(x*x+z*z), 2*(y*z-w*x)],
                          [2*(x*z-w*y), 2*(y*z+w*x), 1-2*(x*x+y*y)]])
            rel = R.T @ (qq[1:4] - qc[1:4])
            good += np.linalg.norm(rel - np.array(l["t_candidate_query"])) < 0.1
        # Recall: queries that had a true revisit (a keyframe older than the exclusion window within
        # 0.3 m and 20 deg yaw... approximated by position) and got a loop.
        kf = np.array([[float(v) for v in l.split()[:4]] for l in open(f"{out}/keyframes.tum") if not l.startswith('#')])
        kf_t = (kf[:, 0] * 1e9).astype(np.int64)
        revisit = 0
        pos = np.array([gt_at(t)[1:4] for t in kf_t])
        for i, t in enumerate(kf_t):
            old = kf_t < t - 5e9
            if old.any() and np.min(np.linalg.norm(pos[old] - pos[i], axis=1)) < 0.3: revisit += 1
        looped = len({l["t_query"] for l in L["loops"] if l["t_query"] - l["t_candidate"] > 5e9})
        tm = L["timing"]
        rows.append(dict(a0=a0, a1=a1, n=len(L["loops"]), prec=good / max(1, len(L["loops"])),
                         rec=min(1.0, looped / max(1, revisit)), q=tm["query"]["median_ms"], q99=tm["query"]["p99_ms"],
                         v=tm["verify"]["median_ms"], pg=tm["pose_graph"]["median_ms"], pgmax=tm["pose_graph"]["max_ms"],
                         mem=s["peak_memory_mib"]))
    if not rows: continue
    m = lambda k: statistics.median(r[k] for r in rows)
    print(f"| {c} | {m('a0'):.4f} | {m('a1'):.4f} | {m('a1')/m('a0'):.2f} | {m('n'):.0f} | {m('prec')*100:.0f} % | {m('rec')*100:.0f} % | "
          f"{m('q'):.2f} / {m('q99'):.2f} | {m('v'):.2f} | {m('pg'):.1f} / {m('pgmax'):.1f} | {m('mem'):.0f} |")
PY
