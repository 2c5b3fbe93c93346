#!/usr/bin/env bash
# Viewer overhead: ROUNDS interleaved rounds of `dkvins run` without the viewer and with
# `--viewer` and a client attached (bench/viewer_light_client.mjs: the event stream plus the image
# after each frame event, as the page asks), threaded and --deterministic. Prints one line per run:
# CPU (user+sys of dkvins, /usr/bin/time), wall (stats.json wall_time_s), trajectory md5, and the
# medians. Usage: bash bench/viewer_overhead.sh DATASET [ROUNDS=5] [CONFIG]
# (e.g. DATASET from `dkvins sim --out /tmp/vsim --trajectory easy --duration 10 --seed 1`).
set -euo pipefail
cd "$(dirname "$0")/.."
dataset=${1:?usage: bench/viewer_overhead.sh DATASET [ROUNDS] [CONFIG]}
rounds=${2:-5}
config=${3:-configs/euroc/stereo_imu.yaml}
out=$(mktemp -d)
port=8394
run() { local tag=$1; shift
  /usr/bin/time -f "%U %S" -o "$out/$tag.time" build/dkvins run --dataset "$dataset" --config "$config" \
    --out "$out/$tag" --overwrite --quiet "$@" >/dev/null 2>&1; }
with_client() { local tag=$1; shift
  run "$tag" "$@" --viewer --viewer-port $port --viewer-wait 60 &
  local pid=$!
  until curl -s -o /dev/null http://127.0.0.1:$port/api/status; do sleep 0.05; done
  node bench/viewer_light_client.mjs http://127.0.0.1:$port/ > "$out/$tag.client"
  wait $pid; }
report() { local tag=$1 u s; read -r u s < "$out/$tag.time"
  echo "$tag cpu $(echo "$u + $s" | bc) wall $(python3 -c "import json;print(round(json.load(open('$out/$tag/stats.json'))['wall_time_s'],2))") md5 $(md5sum < "$out/$tag/trajectory.tum" | cut -c1-8) $(cat "$out/$tag.client" 2>/dev/null || true)"; }
for i in $(seq "$rounds"); do
  for mode in thr det; do
    extra=(); [ $mode = det ] && extra=(--deterministic)
    run ${mode}_plain$i "${extra[@]}"; report ${mode}_plain$i
    with_client ${mode}_client$i "${extra[@]}"; report ${mode}_client$i
  done
done | tee "$out/runs.txt"
python3 - "$out/runs.txt" <<'PY'
import re, statistics as st, sys
d = {}
for l in open(sys.argv[1]):
    f = l.split()
    d.setdefault(re.sub(r'\d+$', '', f[0]), []).append((float(f[2]), float(f[4])))
for k, v in sorted(d.items()):
    print(f"{k:12s} median cpu {st.median(a for a, _ in v):.2f} s, wall {st.median(b for _, b in v):.2f} s ({len(v)} runs)")
PY
