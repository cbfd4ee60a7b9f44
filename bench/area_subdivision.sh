#!/usr/bin/env bash
# The area_subdivision benchmark (issue 14): per scene its triangle count, the subdivision's
# time (built once, before the frames) and what it made (receivers split, polygons, shadow
# triangles drawn per frame), and the frame at 1920×1080 as a ratio to the `none` frame of the
# same run, on `plane-sphere`, `mesh-on-plane` and `mesh-on-plane-loop3` (`--terminator raw`,
# the flat triangles area subdivision is exact for), so the growth with the triangle count
# shows. Prints a Markdown table; the JSON and logs of every run stay in $OUT (default
# out/bench/area_subdivision). Usage: bench/area_subdivision.sh [frames] [warm-up frames]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-5}
warmup=${2:-1}
source bench/setup.sh
bench_setup area_subdivision

rows=()
for scene in plane-sphere mesh-on-plane mesh-on-plane-loop3; do
  for technique in none area_subdivision; do
    RUST_LOG=info "$penumbra" bench --scene "$scene" --technique "$technique" --terminator raw \
      --frames "$frames" --warmup "$warmup" --json "$out/$scene-$technique.json" >/dev/null 2>"$out/$scene-$technique.log"
  done
  triangles=$("$penumbra" scene info "$scene" --json | python3 -c "import json,sys; print(json.load(sys.stdin)['triangles'])")
  rows+=("$scene|$triangles")
done
python3 - "$out" "${rows[@]}" <<'PY'
import json, re, sys
out, rows = sys.argv[1], [r.split("|") for r in sys.argv[2:]]
print("| scene | triangles | subdivision ms | split receivers | polygons | shadow triangles | none ms | frame ms | × none |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for scene, triangles in rows:
    none = json.load(open(f"{out}/{scene}-none.json"))["frame"]["median_ms"]
    run = json.load(open(f"{out}/{scene}-area_subdivision.json"))
    frame = run["frame"]["median_ms"]
    built = sum(b["milliseconds"] for b in run["build"] if "/subdivide/" in b["label"])
    log = open(f"{out}/{scene}-area_subdivision.log").read()
    m = re.search(r"(\d+) split into (\d+) polygons, \d+ failed\), (\d+) shadow triangles", log)
    split, polygons, drawn = m.groups() if m else ("?", "?", "?")
    print(f"| {scene} | {triangles} | {built:.0f} | {split} | {polygons} | {drawn} | {none:.1f} | {frame:.1f} | {frame / none:.2f} |")
PY
