#!/usr/bin/env bash
# The shadow_map benchmark table: every variant's caster ("shadow pass"), blur and lookup
# ("resolve") times and its frame time over the `none` frame, on `columns` (a sun: the warps)
# and `mesh-on-plane-loop3` (235k triangles, a point light: cube and paraboloid), at
# 1920×1080. Prints a Markdown table; the JSON of every run stays in $OUT (default
# out/bench/shadow_map). Usage: bench/shadow_map.sh [frames] [warm-up frames]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-10}
warmup=${2:-2}
source bench/setup.sh
bench_setup shadow_map

# name|--set arguments ("" for the defaults)
common=(
  "none|"
  "hard|"
  "pcf 16|filter=pcf taps=16"
  "poisson 16|filter=poisson taps=16"
  "hardware 2x2|filter=hardware"
  "pcss 16+16|filter=pcss taps=16"
  "vsm|filter=vsm"
  "esm|filter=esm"
)
sun=("lispsm|warp=lispsm" "psm|warp=psm" "cascades 4|warp=cascades" "cascades 2|warp=cascades cascades=2")
omni=("paraboloid|omni=paraboloid" "paraboloid pcf 16|omni=paraboloid filter=pcf taps=16")

run() { # scene, name, sets
  local scene=$1 name=$2 sets=$3 technique=shadow_map args=()
  [ "$name" = none ] && technique=none
  for s in $sets; do args+=(--set "$s"); done
  local file="$out/$scene-${name// /_}.json"
  "$penumbra" bench --scene "$scene" --technique "$technique" ${args[@]+"${args[@]}"} \
    --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null
  echo "$file"
}

table() { # scene, variants...
  local scene=$1; shift
  local files=()
  for v in "$@"; do
    files+=("$(run "$scene" "${v%%|*}" "${v#*|}")")
  done
  python3 - "$scene" "${files[@]}" <<'EOF'
import json, sys
scene, files = sys.argv[1], sys.argv[2:]
runs = [json.load(open(f)) for f in files]
none = runs[0]["frame"]["median_ms"]
print(f"\n{scene} at {runs[0]['width']}x{runs[0]['height']}, {runs[0]['device']}, {runs[0]['timing_source']}, median of {runs[0]['frames']} frames\n")
print("| variant | casters ms | blur ms | lookup ms | frame ms | × none |")
print("|---|---:|---:|---:|---:|---:|")
for f, r in zip(files, runs):
    name = f.rsplit("/", 1)[1][len(scene) + 1:-5].replace("_", " ")
    passes = {p["label"]: p["median_ms"] for p in r["passes"]}
    pick = lambda key: sum(v for k, v in passes.items() if f"/{key}" in k)
    frame = r["frame"]["median_ms"]
    print(f"| {name} | {pick('casters'):.2f} | {pick('blur_'):.2f} | {pick('lookup'):.2f} | {frame:.2f} | {frame / none:.2f} |")
EOF
}

table columns "${common[@]}" "${sun[@]}"
table mesh-on-plane-loop3 "${common[@]}" "${omni[@]}"
