#!/usr/bin/env bash
# The light_map benchmark (issue 15): the bake's time, rays per second and atlas memory against
# its texel count (plane-sphere and area-light at 8, 16, 32, 64 texels per metre; no cache, so
# every run bakes), and the frame at 1920×1080 as a ratio to the `none` frame of the same run,
# next to the other techniques' defaults. Prints Markdown tables; JSON and logs stay in $OUT
# (default out/bench/light_map). Usage: bench/light_map.sh [frames] [warm-up frames]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-5}
warmup=${2:-1}
source bench/setup.sh
bench_setup light_map

echo "## The bake"
echo
echo "| scene | texels/m | atlas | texels covered | bake ms | M rays/s | atlas MB |"
echo "|---|---:|---|---:|---:|---:|---:|"
for scene in plane-sphere area-light; do
  for density in 8 16 32 64; do
    log="$out/bake-$scene-$density.log"
    RUST_LOG=info "$penumbra" render --scene "$scene" --technique light_map --set cache=off \
      --set texels_per_metre=$density --width 64 --out "$out/bake-$scene-$density.png" 2>"$log"
    python3 - "$scene" "$density" "$log" <<'PY'
import re, sys
scene, density, log = sys.argv[1], sys.argv[2], open(sys.argv[3]).read()
m = re.search(r"(\d+) × (\d+) atlas at ([\d.]+) texels/m \((\d+) texels covered\), baked (\d+) rays in (\d+) ms \(([\d.]+) M rays/s\), ([\d.]+) MB", log)
w, h, d, covered, rays, ms, rate, mb = m.groups()
print(f"| {scene} | {d} | {w} × {h} | {covered} | {ms} | {rate} | {mb} |")
PY
  done
done

for scene in plane-sphere area-light; do
  files=()
  for technique in none light_map shadow_map shadow_volume area_subdivision ray_traced; do
    file="$out/$scene-$technique.json"
    "$penumbra" bench --scene "$scene" --technique "$technique" --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null 2>&1
    files+=("$file|$technique")
  done
  python3 - "$scene" "${files[@]}" <<'PY'
import json, sys
scene, entries = sys.argv[1], [e.split("|") for e in sys.argv[2:]]
runs = [(json.load(open(f)), name) for f, name in entries]
first = runs[0][0]
none = first["frame"]["median_ms"]
print(f"\n## {scene} at {first['width']}x{first['height']}, {first['device']}, median of {first['frames']} frames\n")
print("| technique | frame ms | × none | built once, ms |")
print("|---|---:|---:|---:|")
for r, name in runs:
    frame = r["frame"]["median_ms"]
    built = sum(b["milliseconds"] for b in r.get("build", []))
    print(f"| {name} | {frame:.1f} | {frame / none:.2f} | {built:.0f} |")
PY
done
