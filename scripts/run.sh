#!/usr/bin/env bash
# The main job: the comparison report of the built-in `area-light` scene, every technique
# against the CPU reference, with the soft-shadow techniques at several costs (PCSS, and
# multi_point over both bases at N = 4, 16, 64, layered_attenuation at N = 4, 16 and its default
# 64, ray_traced at N = 1, 4, 64 besides its default 16, and with the bilateral filter at N = 1,
# 4, and penumbra_map's paper intensity besides its default) for the error-versus-time chart, in
# out/report/
# (open out/report/report.html).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
cargo run --release --quiet -p penumbra-cli -- compare --scene area-light --out out/report \
  --variant "shadow_map filter=pcss" \
  --variant "penumbra_map intensity=paper" \
  --sweep "multi_point base=shadow_map samples=4,16,64" \
  --sweep "multi_point base=shadow_volume samples=4,16,64" \
  --sweep "layered_attenuation samples=4,16" \
  --sweep "ray_traced samples=1,4,64" \
  --sweep "ray_traced denoise=bilateral samples=1,4" "$@"
