#!/usr/bin/env bash
# Frame times of two `penumbra` binaries side by side (a change's before and after): every
# technique's default, and the variants given, on `columns` (a sun) and `mesh-on-plane-loop3`
# (235k triangles, a point light), at 1920×1080, runs interleaved so that drift in the
# machine's speed hits both alike. Prints a Markdown table of median frame times (ms) and of
# the passes that differ most. Usage:
#   bench/compare_binaries.sh OLD NEW [frames] [warm-up]
set -euo pipefail
old=${1:?usage: compare_binaries.sh OLD NEW [frames] [warm-up]}
new=${2:?usage: compare_binaries.sh OLD NEW [frames] [warm-up]}
frames=${3:-8}
warmup=${4:-2}
out=$(mktemp -d)
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$out}

# technique|--set words
variants=(
  "none|"
  "shadow_map|"
  "shadow_map|filter=pcf taps=16"
  "shadow_volume|"
  "planar_projection|"
  "projective_texture|"
)
rows=()
for scene in columns mesh-on-plane-loop3; do
  for v in "${variants[@]}"; do
    technique=${v%%|*}
    args=()
    for s in ${v#*|}; do args+=(--set "$s"); done
    stem="$out/$scene-$technique-$(echo "${v#*|}" | tr ' =' '_-')"
    for side in old new; do
      bin=$old; [ $side = new ] && bin=$new
      "$bin" bench --scene "$scene" --technique "$technique" ${args[@]+"${args[@]}"} \
        --frames "$frames" --warmup "$warmup" --json "$stem.$side.json" >/dev/null
    done
    rows+=("$scene|$v|$stem")
  done
done
python3 - "${rows[@]}" <<'PY'
import json, sys
print("| scene | technique | old frame ms | new frame ms | new / old | passes old → new (median ms) |")
print("|---|---|---:|---:|---:|---|")
for row in sys.argv[1:]:
    scene, technique, sets, stem = row.split("|")
    old, new = (json.load(open(f"{stem}.{side}.json")) for side in ("old", "new"))
    o, n = old["frame"]["median_ms"], new["frame"]["median_ms"]
    passes = lambda run: {p["label"]: p["median_ms"] for p in run["passes"]}
    po, pn = passes(old), passes(new)
    labels = list(dict.fromkeys(list(po) + list(pn)))
    detail = ", ".join(f"{l} {po.get(l, 0):.0f}→{pn.get(l, 0):.0f}" for l in labels)
    name = technique + (f" {sets}" if sets else "")
    print(f"| {scene} | {name} | {o:.1f} | {n:.1f} | {n / o:.2f} | {detail} |")
PY
