#!/usr/bin/env bash
# The ray_traced benchmark (issue 13). First `penumbra bench rays` on `mesh-on-plane-loop3`
# (235k triangles, one shadow ray per visible pixel of a 1024² view toward its point light):
# the GPU tracer's shadow rays per second beside the CPU tracer's on 1 and 2 threads, the same
# rays in one run. Then frames at 1920×1080 on `plane-sphere` and `mesh-on-plane-loop3` (point
# lights: one ray per pixel) and `area-light` (N = 1, 16 rays per pixel, and the bilateral
# filter at N = 4, 16), each as a ratio to the `none` frame of the same run, next to
# shadow_map and shadow_volume. Prints Markdown tables; the JSON of every run stays in $OUT
# (default out/bench/ray_traced). The error each reaches is in `penumbra compare`, e.g.
#   penumbra compare --scene area-light --sweep "ray_traced samples=1,4,16,64" ...
# Usage: bench/ray_traced.sh [frames] [warm-up frames]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-3}
warmup=${2:-1}
source bench/setup.sh
bench_setup ray_traced

echo "## Shadow rays per second"
echo
"$penumbra" bench rays --scene mesh-on-plane-loop3 --seconds 2 --json "$out/rays.json"

# name|technique|--set words
point=(
  "none|none|"
  "shadow_map|shadow_map|"
  "shadow_volume|shadow_volume|"
  "ray_traced|ray_traced|"
)
area=(
  "none|none|"
  "shadow_map pcss|shadow_map|filter=pcss"
  "shadow_volume (centre)|shadow_volume|"
  "ray_traced N=1|ray_traced|samples=1"
  "ray_traced N=4 bilateral|ray_traced|samples=4 denoise=bilateral"
  "ray_traced N=16|ray_traced|samples=16"
  "ray_traced N=16 bilateral|ray_traced|samples=16 denoise=bilateral"
)

for scene in plane-sphere mesh-on-plane-loop3 area-light; do
  if [ "$scene" = area-light ]; then variants=("${area[@]}"); else variants=("${point[@]}"); fi
  files=()
  for v in "${variants[@]}"; do
    IFS='|' read -r name technique sets <<<"$v"
    args=()
    for s in $sets; do args+=(--set "$s"); done
    file="$out/$scene-${name// /_}.json"
    "$penumbra" bench --scene "$scene" --technique "$technique" ${args[@]+"${args[@]}"} \
      --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null
    files+=("$file|$name")
  done
  python3 - "$scene" "${files[@]}" <<'PY'
import json, sys
scene, entries = sys.argv[1], [e.split("|") for e in sys.argv[2:]]
runs = [(json.load(open(f)), name) for f, name in entries]
first = runs[0][0]
none = first["frame"]["median_ms"]
print(f"\n## {scene} at {first['width']}x{first['height']}, {first['device']}, {first['timing_source']}, median of {first['frames']} frames\n")
print("| variant | frame ms | × none | ray_traced passes ms |")
print("|---|---:|---:|---:|")
for r, name in runs:
    frame = r["frame"]["median_ms"]
    traced = sum(p["median_ms"] for p in r["passes"] if p["label"].startswith("ray_traced/"))
    print(f"| {name} | {frame:.1f} | {frame / none:.2f} | {traced:.1f} |" if traced else f"| {name} | {frame:.1f} | {frame / none:.2f} | |")
PY
done
