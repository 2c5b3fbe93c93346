#!/usr/bin/env bash
# Configures and builds dkvins. Usage: scripts/build.sh [release|asan]  (default release)
# release -> build/, asan -> build-asan/ (AddressSanitizer + UndefinedBehaviorSanitizer).
set -euo pipefail
cd "$(dirname "$0")/.."
flavor=${1:-release}
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true CCACHE_COMPRESS=true
case "$flavor" in
  release) dir=build; flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan) dir=build-asan; flags=(-DCMAKE_BUILD_TYPE=Release -DDKVINS_SANITIZE=ON -DDKVINS_BUILD_BENCH=OFF)
        # Release: the modules left uninstrumented (DKVINS_SANITIZE_MODULES, CMakeLists.txt) then
        # compile with the Release build's command lines, and ccache gives their objects back.
        # The models are plain files: reuse the Release build's export when there is one.
        [ -f build/models/xfeat.pt ] && flags+=(-DDKVINS_PREBUILT_MODELS="$PWD/build/models") ;;
  *) echo "usage: $0 [release|asan]" >&2; exit 2 ;;
esac
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S . -B "$dir" "${generator[@]}" -DDKVINS_WERROR=ON "${flags[@]}" >/dev/null
cmake --build "$dir" -j "$(nproc)"
