#!/usr/bin/env bash
# The soft-shadow benchmark table (issue 12): on `area-light` and `cornell` at 1920×1080, the
# `none` frame, `multi_point` with N = 4, 16, 64 points over both bases, `layered_attenuation`
# with N = 16, 64, the hard map, PCSS and `penumbra_map` (issue 29: its default and intensity=paper, with its
# penumbra pass apart), each as a ratio to the `none` frame of the same run, with the cost per
# point ((frame − none) / N); then penumbra_map on `mesh-on-plane-loop3` (235 k triangles, its
# light given a 0.3 m sphere), the silhouette-heavy case. layered_attenuation's map is built once, before the frames:
# its build time is a column of its own (the JSON's `build`), not part of the frame.
# Prints a Markdown table; the JSON of every run stays in $OUT (default out/bench/soft_shadows).
# The error each reaches is in `penumbra compare` (its error-versus-time chart), e.g.
#   penumbra compare --scene area-light --sweep "multi_point samples=4,16,64" ...
# Usage: bench/soft_shadows.sh [frames] [warm-up frames]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-5}
warmup=${2:-1}
source bench/setup.sh
bench_setup soft_shadows

# name|technique|--set words|points per area light (0: not a point method)
variants=(
  "none|none||0"
  "shadow_map hard|shadow_map||0"
  "pcss|shadow_map|filter=pcss|0"
  "multi_point shadow_map N=4|multi_point|base=shadow_map samples=4|4"
  "multi_point shadow_map N=16|multi_point|base=shadow_map samples=16|16"
  "multi_point shadow_map N=64|multi_point|base=shadow_map samples=64|64"
  "multi_point shadow_volume N=4|multi_point|base=shadow_volume samples=4|4"
  "multi_point shadow_volume N=16|multi_point|base=shadow_volume samples=16|16"
  "multi_point shadow_volume N=64|multi_point|base=shadow_volume samples=64|64"
  "layered_attenuation N=16|layered_attenuation|samples=16|16"
  "layered_attenuation N=64|layered_attenuation|samples=64|64"
  "penumbra_map|penumbra_map||0"
  "penumbra_map paper|penumbra_map|intensity=paper|0"
)

for scene in area-light cornell; do
  files=()
  for v in "${variants[@]}"; do
    IFS='|' read -r name technique sets points <<<"$v"
    args=()
    for s in $sets; do args+=(--set "$s"); done
    file="$out/$scene-${name// /_}.json"
    "$penumbra" bench --scene "$scene" --technique "$technique" ${args[@]+"${args[@]}"} \
      --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null
    files+=("$file|$name|$points")
  done
  python3 - "$scene" "${files[@]}" <<'PY'
import json, sys
scene, entries = sys.argv[1], [e.split("|") for e in sys.argv[2:]]
runs = [(json.load(open(f)), name, int(points)) for f, name, points in entries]
first = runs[0][0]
none = first["frame"]["median_ms"]
print(f"\n{scene} at {first['width']}x{first['height']}, {first['device']}, {first['timing_source']}, median of {first['frames']} frames\n")
print("| variant | frame ms | × none | ms per point | built once, ms | penumbra pass ms |")
print("|---|---:|---:|---:|---:|---:|")
for r, name, points in runs:
    frame = r["frame"]["median_ms"]
    per_point = f"{(frame - none) / points:.2f}" if points else ""
    # The whole build per light (its steps are further entries labelled .../peel and so on).
    build = sum(b["milliseconds"] for b in r.get("build", []) if b["label"].count("/") == 2)
    built = f"{build:.0f}" if r.get("build") else ""
    penumbra = sum(p["median_ms"] for p in r["passes"] if p["label"].startswith("penumbra_map/penumbra/"))
    print(f"| {name} | {frame:.1f} | {frame / none:.2f} | {per_point} | {built} | {f'{penumbra:.1f}' if penumbra else ''} |")
PY
done

# The silhouette-heavy case: every pass of penumbra_map and the hard map on 235 k triangles.
for technique in shadow_map penumbra_map; do
  file="$out/mesh-on-plane-loop3-$technique.json"
  "$penumbra" bench --scene mesh-on-plane-loop3 --technique "$technique" \
    $( [ "$technique" = penumbra_map ] && echo --set light_size=0.3 ) \
    --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null
  python3 - "$file" "$technique" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
passes = ", ".join(f"{p['label']} {p['median_ms']:.1f}" for p in r["passes"])
print(f"\nmesh-on-plane-loop3 {sys.argv[2]}: frame {r['frame']['median_ms']:.1f} ms ({passes})")
PY
done
