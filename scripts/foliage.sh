#!/usr/bin/env bash
# The materials job: the comparison report of the built-in `foliage` scene (alpha-tested leaf
# cards, a cut-out fence and two overlapping translucent panes on a textured ground, under a sun
# and a small rect light), every technique against the CPU reference, each entry's parameter
# column saying how it handles cut-outs and translucent casters, in out/foliage/ (open
# out/foliage/report.html).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
cargo run --release --quiet -p penumbra-cli -- compare --scene foliage --out out/foliage \
  --variant "shadow_map filter=pcf taps=16" \
  --variant "shadow_map filter=pcss" \
  --variant "ray_traced samples=64" "$@"
