#!/usr/bin/env bash
# The ambient-occlusion benchmark table (issue 28): every method's own passes (the method, its
# blur and upsample) and its frame time over the frame without ambient occlusion (`--ao none`),
# technique `none` under an ambient sky (--ambient 1), at 1920×1080, on `plane-sphere` and
# `mesh-on-plane-loop3` (235k triangles). Prints a Markdown table; the JSON of every run stays
# in $OUT (default out/bench/ambient_occlusion). The methods' error against the reference is
# `penumbra compare --ao` (and tests/ao_bounds.txt), not timed here.
# Usage: bench/ambient_occlusion.sh [frames] [warm-up frames]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-5}
warmup=${2:-1}
source bench/setup.sh
bench_setup ambient_occlusion

# name|method|--set ao.* arguments (keys without the prefix; "" for the defaults)
variants=(
  "none|none|"
  "gtao half|gtao|resolution=half"
  "gtao half, 4 slices × 6 steps|gtao|resolution=half directions=4 steps=6"
  "gtao full|gtao|"
  "gtao bitmask half|gtao|resolution=half bitmask=true"
  "hbao half|hbao|resolution=half"
  "hbao full|hbao|"
  "ssao half|ssao|resolution=half"
  "ssao full|ssao|"
  "ray_traced 4|ray_traced|samples=4"
  "ray_traced 4 denoised|ray_traced|samples=4 denoise=bilateral"
)

table() { # scene
  local scene=$1 files=()
  for v in "${variants[@]}"; do
    IFS='|' read -r name method sets <<<"$v"
    local args=()
    for s in $sets; do args+=(--set "ao.$s"); done
    local file="$out/$scene-${name//[ ,×]/_}.json"
    "$penumbra" bench --scene "$scene" --ambient 1 --ao "$method" ${args[@]+"${args[@]}"} \
      --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null 2>&1
    files+=("$name=$file")
  done
  python3 - "$scene" "${files[@]}" <<'PY'
import json, sys
scene, entries = sys.argv[1], [e.split("=", 1) for e in sys.argv[2:]]
runs = [(name, json.load(open(f))) for name, f in entries]
base = runs[0][1]
none = base["frame"]["median_ms"]
print(f"\n{scene} at {base['width']}x{base['height']}, {base['device']}, {base['timing_source']}, median of {base['frames']} frames\n")
print("| method | AO pass ms | blur + upsample ms | frame ms | × no AO |")
print("|---|---:|---:|---:|---:|")
for name, r in runs:
    passes = {p["label"]: p["median_ms"] for p in r["passes"]}
    ao = [(k, v) for k, v in passes.items() if k.startswith("ambient_occlusion/")]
    filters = sum(v for k, v in ao if k.rsplit("/", 1)[1] in ("blur_x", "blur_y", "upsample", "denoise"))
    method = sum(v for _, v in ao) - filters
    frame = r["frame"]["median_ms"]
    print(f"| {name} | {method:.1f} | {filters:.1f} | {frame:.1f} | {frame / none:.2f} |")
PY
}

table plane-sphere
table mesh-on-plane-loop3
