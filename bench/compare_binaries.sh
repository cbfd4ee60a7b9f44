#!/usr/bin/env bash
# Frame times of two `penumbra` binaries side by side (a change's before and after): every
# technique's default and the variants below, on `columns` (a sun) and `mesh-on-plane-loop3`
# (235k triangles, a point light), at 1920×1080. The runs are interleaved (old, new, old, …)
# over `rounds` rounds, so that drift in the machine's speed hits both alike; each cell is the
# median over the rounds of each run's median frame. Prints a Markdown table. Usage:
#   bench/compare_binaries.sh OLD NEW [frames] [warm-up] [rounds]
set -euo pipefail
old=${1:?usage: compare_binaries.sh OLD NEW [frames] [warm-up] [rounds]}
new=${2:?usage: compare_binaries.sh OLD NEW [frames] [warm-up] [rounds]}
frames=${3:-8}
warmup=${4:-2}
rounds=${5:-3}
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
for round in $(seq "$rounds"); do
  for scene in columns mesh-on-plane-loop3; do
    for v in "${variants[@]}"; do
      technique=${v%%|*}
      args=()
      for s in ${v#*|}; do args+=(--set "$s"); done
      stem="$out/$scene-$technique-$(echo "${v#*|}" | tr ' =' '_-')"
      for side in old new; do
        bin=$old; [ $side = new ] && bin=$new
        "$bin" bench --scene "$scene" --technique "$technique" ${args[@]+"${args[@]}"} \
          --frames "$frames" --warmup "$warmup" --json "$stem.$side.$round.json" >/dev/null 2>&1
      done
      [ "$round" = 1 ] && rows+=("$scene|$v|$stem")
    done
  done
done
python3 - "$rounds" "${rows[@]}" <<'PY'
import json, statistics, sys
rounds = int(sys.argv[1])
print(f"| scene | technique | old frame ms | new frame ms | new / old | passes, old → new (median ms) |")
print("|---|---|---:|---:|---:|---|")
for row in sys.argv[2:]:
    scene, technique, sets, stem = row.split("|")
    runs = {side: [json.load(open(f"{stem}.{side}.{r}.json")) for r in range(1, rounds + 1)] for side in ("old", "new")}
    frame = {side: statistics.median(run["frame"]["median_ms"] for run in runs[side]) for side in runs}
    def passes(side):
        labels = {}
        for run in runs[side]:
            for p in run["passes"]:
                labels.setdefault(p["label"], []).append(p["median_ms"])
        return {label: statistics.median(ms) for label, ms in labels.items()}
    po, pn = passes("old"), passes("new")
    labels = list(dict.fromkeys(list(po) + list(pn)))
    detail = ", ".join(f"{l} {po[l]:.0f}→{pn[l]:.0f}" if l in po and l in pn else (f"{l} {po[l]:.0f}→–" if l in po else f"{l} –→{pn[l]:.0f}") for l in labels)
    name = technique + (f" {sets}" if sets else "")
    print(f"| {scene} | {name} | {frame['old']:.1f} | {frame['new']:.1f} | {frame['new'] / frame['old']:.2f} | {detail} |")
PY
