#!/usr/bin/env bash
# ThreadSanitizer on the threaded pipeline (front-end thread + estimator thread, bounded queue):
# builds the CLI with -fsanitize=thread (build-tsan/; quick mode by default, see below) and runs `dkvins run` WITHOUT
# --deterministic on a short simulated feature sequence and on the real EuRoC slice (images).
# Exit 1 if TSan reports anything. Usage: scripts/tsan.sh
set -euo pipefail
cd "$(dirname "$0")/.."
build=${DKVINS_TSAN_BUILD_DIR:-build-tsan}
shared=${DKVINS_SHARED_DIR:-../shared}
export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=true CCACHE_COMPRESS=true
if [ "${DKVINS_TSAN_FULL:-0}" = 1 ]; then
  # Everything instrumented (~72 objects; 15-20 min with a cold ccache).
  mkdir -p "$build"
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS="-fsanitize=thread -fno-omit-frame-pointer" -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread \
    -DDKVINS_BUILD_TESTS=OFF -DDKVINS_BUILD_BENCH=OFF > "$build/cmake.log"
  ninja -C "$build" -j "${DKVINS_JOBS:-2}" dkvins
  bin="$build/dkvins"
else
  # Quick (default): instrument the threading code -- core (bounded queue, logging), pipeline
  # (producer/consumer in vio_runner, frame sources) and loop (the loop-closure thread) -- and link the CLI and the other modules
  # uninstrumented from the Release build ($DKVINS_BUILD_DIR, default build/). Races inside the
  # estimator or front-end themselves are then not seen; DKVINS_TSAN_FULL=1 for those.
  rel=${DKVINS_BUILD_DIR:-build}
  cmake -S . -B "$rel" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null  # keeps the build's other options
  ninja -C "$rel" -j "${DKVINS_JOBS:-2}" dkvins
  mkdir -p "$build/obj"
  objdir=$(realpath "$build/obj")
  objs=()
  # The Release compile commands of those files, re-run with -fsanitize=thread into $objdir.
  while IFS= read -r cmd; do
    src=${cmd##* -c }
    o="$objdir/$(basename "$(dirname "$src")")_$(basename "$src").o"
    # Up to date when newer than the Release object, which ninja rebuilds when a header changes.
    rel_o="$rel/$(echo "$cmd" | sed -E 's#.* -o ([^ ]+) .*#\1#')"
    cmd=$(echo "$cmd" | sed -E -e "s# -o [^ ]+# -o $o#" -e 's# -MD -MT [^ ]+ -MF [^ ]+##' -e 's# -O3# -O1 -g -fsanitize=thread -fno-omit-frame-pointer -Wno-error#')
    [ "$o" -nt "$rel_o" ] || (cd "$rel" && eval "$cmd")
    objs+=("$o")
  done < <(ninja -C "$rel" -t commands dkvins | grep -E -- ' -c [^ ]*/(src/core|src/pipeline|src/loop)/[^ /]+\.cpp$')
  # The Release link line, our objects first instead of core's and pipeline's.
  link=$(ninja -C "$rel" -t commands dkvins | tail -1 | sed -e 's/^: && //' -e 's/ && :$//')
  link=$(echo "$link" | sed -E -e 's# src/core/libdkvins_core\.a##g' -e 's# src/pipeline/libdkvins_pipeline\.a##g' -e 's# src/loop/libdkvins_loop\.a##g' -e 's# -o dkvins # #')
  bin=$(realpath -m "$build/dkvins")
  (cd "$rel" && eval "${link%% *} -fsanitize=thread ${objs[*]} ${link#* } -o $bin")
fi
# Loop closure runs in its own thread: give the binary the default vocabulary (built by the
# Release build, target vocab_default) so that thread is exercised too.
voc=${DKVINS_BUILD_DIR:-build}/vocab/orb_default.bin
if [ -f "$voc" ]; then mkdir -p "$build/vocab" && cp "$voc" "$build/vocab/"; else echo "tsan: $voc absent, loop closure off"; fi
work="$build/tsan_run"
rm -rf "$work" && mkdir -p "$work"
# Uninstrumented libraries (OpenCV, Ceres, libgomp) can only give false positives through
# their own pools: keep their thread counts at 1 where the config allows.
# GDAL (behind OpenCV's imread) takes two of its own mutexes in both orders: a lock-order report
# inside libgdal, from the one image-loading thread, not dkvins code.
printf 'deadlock:libgdal.so\n' > "$work/tsan.supp"
export TSAN_OPTIONS="halt_on_error=0 exitcode=66 second_deadlock_stack=1 history_size=4 suppressions=$(realpath "$work/tsan.supp") ${TSAN_OPTIONS:-}"
export OPENCV_FOR_THREADS_NUM=1
"$bin" sim --out "$work/sim" --features-only --duration 6 --landmarks 600 --quiet
status=0
run() {  # run NAME DATASET [extra args]
  local name=$1 data=$2; shift 2
  set +e
  "$bin" run --dataset "$data" --config configs/euroc/stereo_imu.yaml --out "$work/out_$name" \
    --no-progress --overwrite "$@" > "$work/$name.log" 2>&1
  local rc=$?
  set -e
  local races
  races=$(grep -c 'WARNING: ThreadSanitizer' "$work/$name.log" || true)
  echo "tsan $name: exit $rc, $races report(s) (log $work/$name.log)"
  if [ "$rc" -ne 0 ] || [ "$races" -ne 0 ]; then status=1; grep -A12 'WARNING: ThreadSanitizer' "$work/$name.log" | head -60; fi
}
run sim_features "$work/sim"
[ -d "$shared/data/euroc_v101_micro" ] && run euroc_images "$shared/data/euroc_v101_micro" --max-frames 60
exit $status
