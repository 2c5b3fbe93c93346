#!/usr/bin/env bash
# Downloads the learned-feature weights dkvins can use and exports them for the C++ runtime.
#
# RUN THIS ON A MACHINE WITH INTERNET ACCESS. It cannot run on the project's build machines
# (they have no internet); there, only ../shared/models/aliked is available and
# tools/models/export_aliked.py exports it directly.
#
#   scripts/fetch_models.sh [--out DIR] [--trust-on-first-use] [--no-export]
#
# Files (into DIR, default models/ at the repository root, which is git-ignored):
#   depth-save.pth            DISK, cvlab-epfl/disk (Tyszkiewicz et al., NeurIPS 2020)
#   superpoint_lightglue.pth  LightGlue for SuperPoint  } cvg/LightGlue release v0.1_arxiv
#   disk_lightglue.pth        LightGlue for DISK        } (Lindenberger et al., ICCV 2023)
#   aliked_lightglue.pth      LightGlue for ALIKED      }
#   aliked-{t16,n16,n32}.pth  ALIKED, Shiaoming/ALIKED @ 683d7c65 (IEEE TIM 2023)
# Every file is checked against the sha256 pinned below; a mismatch deletes the download and
# fails. The pins are not from the upstream projects (they publish none): the ALIKED ones are
# those of ../shared/models/aliked/README.md; the others were taken from public third-party
# manifests listing these files (depth-save.pth and disk_lightglue.pth agree across two
# independent ones; the same manifest's ALIKED hashes equal ours). A file without a pin is
# refused unless --trust-on-first-use is given, in which case its hash is printed and
# recorded in DIR/tofu.sha256 for later runs.
# Afterwards it calls tools/models/export_disk.py and export_aliked.py (TorchScript + ONNX
# into DIR), using Debian's /usr/bin/python3 with torch and onnx (scripts/install_deps.sh).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="$ROOT/models"
TOFU=0
EXPORT=1
PY=/usr/bin/python3
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --trust-on-first-use) TOFU=1; shift ;;
    --no-export) EXPORT=0; shift ;;
    -h|--help) sed -n '2,27p' "$0"; exit 0 ;;
    *) echo "fetch_models: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

LG=https://github.com/cvg/LightGlue/releases/download/v0.1_arxiv
AL=https://github.com/Shiaoming/ALIKED/raw/683d7c65197395c0b3f01ebe76e1084a27e73a65/models
# name | url | sha256 (empty: unpinned)
FILES=(
  "depth-save.pth|https://github.com/cvlab-epfl/disk/raw/master/depth-save.pth|9c2ee4ded238892dfa51569941372601e35e4a74aa6f84ea80053d2ab1c07abe"
  "superpoint_lightglue.pth|$LG/superpoint_lightglue.pth|6ff7040d0a497fc6639337946d7538dae07428c18f77a067a0b5a960e7cc551a"
  "disk_lightglue.pth|$LG/disk_lightglue.pth|b5b21d47ea24f2c5e501aec9c91b9716e4c8c3429a4dc1e615c133c4c9378335"
  "aliked_lightglue.pth|$LG/aliked_lightglue.pth|d975e965b105311a6143194852297dff4f02aea5cc2e10cecfed966ca0e22503"
  "aliked-t16.pth|$AL/aliked-t16.pth|56782336919db220144a884e710e2b6af13b3b8f8da15b915a239078ab471085"
  "aliked-n16.pth|$AL/aliked-n16.pth|5be8704840ed662d9d8c561bf7279c222092674e7eb05fd0feab94899e9d82f2"
  "aliked-n32.pth|$AL/aliked-n32.pth|055283fd1624d3ab46a05c3b617b1a79a3f28d1f551737eef2d653e8c8232890"
)

if command -v curl >/dev/null; then
  fetch() { curl -fL --retry 3 -o "$2" "$1"; }
elif command -v wget >/dev/null; then
  fetch() { wget -q -O "$2" "$1"; }
else
  echo "fetch_models: needs curl or wget" >&2; exit 2
fi
command -v sha256sum >/dev/null || { echo "fetch_models: needs sha256sum" >&2; exit 2; }

mkdir -p "$OUT"
TOFU_FILE="$OUT/tofu.sha256"
for entry in "${FILES[@]}"; do
  IFS='|' read -r name url pin <<<"$entry"
  dest="$OUT/$name"
  if [ -z "$pin" ] && [ -f "$TOFU_FILE" ]; then
    pin="$(awk -v n="$name" '$2 == n {print $1}' "$TOFU_FILE")"
  fi
  if [ -z "$pin" ] && [ "$TOFU" -eq 0 ]; then
    echo "fetch_models: $name has no pinned sha256; refusing it (rerun with --trust-on-first-use to accept and record it)" >&2
    exit 3
  fi
  if [ ! -f "$dest" ]; then
    echo "fetch_models: downloading $name"
    fetch "$url" "$dest.part"
    mv "$dest.part" "$dest"
  fi
  got="$(sha256sum "$dest" | cut -d' ' -f1)"
  if [ -z "$pin" ]; then
    echo "fetch_models: TRUST ON FIRST USE: $name sha256 $got (recorded in $TOFU_FILE)"
    echo "$got  $name" >>"$TOFU_FILE"
  elif [ "$got" != "$pin" ]; then
    echo "fetch_models: $name: sha256 $got does not match the pinned $pin; deleted it" >&2
    rm -f "$dest"
    exit 4
  else
    echo "fetch_models: $name ok (sha256 verified)"
  fi
done

if [ "$EXPORT" -eq 1 ]; then
  "$PY" "$ROOT/tools/models/export_disk.py" --out "$OUT" --weights "$OUT/depth-save.pth"
  "$PY" "$ROOT/tools/models/export_aliked.py" --out "$OUT" --variant all --weights-dir "$OUT"
fi
echo "fetch_models: done: $OUT"
