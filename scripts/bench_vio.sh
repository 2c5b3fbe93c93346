#!/usr/bin/env bash
# Builds the benchmarks (Release, build/) and runs the VIO benchmark.
# Usage: [BUILD_DIR=build] scripts/bench_vio.sh [dkvins_bench_vio options...]
#   default options: --repeat 3 --json $BUILD_DIR/bench_vio.json --markdown $BUILD_DIR/bench_vio.md
#   e.g. scripts/bench_vio.sh --cases easy_stereo_imu --repeat 1
# Simulated sequences are cached in build/bench_data/ (first run: a few minutes to render them).
# Also: build/dkvins_bench_preintegration (Google Benchmark micro-benchmarks of the IMU hot paths).
# Timings depend on the machine and its load; nothing asserts on them.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${BUILD_DIR:-build}
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true CCACHE_COMPRESS=true
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DDKVINS_WERROR=ON -DDKVINS_BUILD_BENCH=ON >/dev/null
targets=(dkvins_bench_vio)
grep -q dkvins_bench_preintegration "$dir/build.ninja" 2>/dev/null && targets+=(dkvins_bench_preintegration)
cmake --build "$dir" -j "$(nproc)" --target "${targets[@]}"
args=("$@")
[ ${#args[@]} -eq 0 ] && args=(--repeat 3 --json "$dir/bench_vio.json" --markdown "$dir/bench_vio.md")
exec "./$dir/dkvins_bench_vio" "${args[@]}"
