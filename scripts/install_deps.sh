#!/usr/bin/env bash
# Installs everything dkvins needs from Debian 12 packages. Idempotent, non-interactive.
set -euo pipefail
PACKAGES=(
  build-essential cmake ninja-build ccache git pkg-config
  libeigen3-dev libceres-dev libopencv-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  libspdlog-dev libfmt-dev nlohmann-json3-dev
  python3-numpy python3-matplotlib
  # ROS bags: chunk decompression (libbz2, liblz4); the bag tests write bags with Debian's
  # python3-rosbag (no ROS installation), python3-roslz4 for lz4 chunks
  libbz2-dev liblz4-dev python3-rosbag python3-roslz4 python3-sensor-msgs
  # 8-bit grey PNGs (src/io/png_grey.cpp) inflated by libdeflate
  libdeflate-dev
  # rosbag2 bags (sqlite3 storage); the tests' rosbag2 writer (tools/euroc_to_rosbag2.py) needs
  # PIL for raw images
  libsqlite3-dev python3-pil
  libtorch-dev python3-torch python3-onnx clang libclang-rt-14-dev
  # Debian's LibTorch calls whatever libblas.so.3 is installed: with only the reference/ATLAS
  # BLAS, LightGlue's attention runs 5-6x slower. OpenBLAS (OpenMP build, so it follows
  # LibTorch's thread count) takes over the libblas.so.3 alternative.
  libopenblas0-openmp
  # The browser viewer (src/viewer, web/): its HTTP server, npm for the page's JavaScript
  # (three.js, gaussian-splats-3d), and headless Chromium for the page tests.
  libcpp-httplib-dev chromium
)
# Node.js with npm: Debian's packages unless the machine already has both (a nodesource nodejs,
# which bundles npm, conflicts with Debian's npm package).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then PACKAGES+=(nodejs npm); fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# The viewer page's npm packages (exact versions of web/package-lock.json) into web/node_modules;
# the build embeds them into dkvins. Without them the build still succeeds (the viewer says so).
install_web() {
  local web
  web="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/web"
  if [ -d "$web/node_modules/three" ] && [ -d "$web/node_modules/playwright-core" ]; then return 0; fi
  echo "install_deps: npm ci in $web"
  (cd "$web" && npm ci --no-audit --no-fund) || echo "install_deps: npm ci failed: the viewer page will lack three.js"
}
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  install_web
  exit 0
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
install_web
