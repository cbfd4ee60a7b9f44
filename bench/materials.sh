#!/usr/bin/env bash
# What real materials cost (issue 25), at 1920×1080, as ratios to the same scene without them:
#
# 1. The G-buffer with a textured ground (sphere-box-textured-1m, a 1024² trilinear texture)
#    against material factors alone (sphere-box-1m), technique none.
# 2. shadow_map's caster pass with alpha-tested cut-outs, and its transmittance map's passes,
#    against today's hard shadow map of the same geometry drawn opaque (`--opaque`): foliage
#    with 20 000 leaf cards (foliage-20k) under its sun and its rect light, hard and PCF 16.
#
# The two runs of each ratio are made one after the other (drift on a shared machine hits both
# alike); each is the median of `frames` frames. Prints Markdown tables; the JSON of every run
# stays in $OUT (default out/bench/materials). Usage: bench/materials.sh [frames] [warm-up]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-10}
warmup=${2:-2}
source bench/setup.sh
bench_setup materials

run() { # file stem, scene, technique, extra arguments...
  local file="$out/$1.json" scene=$2 technique=$3
  shift 3
  "$penumbra" bench --scene "$scene" --technique "$technique" "$@" --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null
  echo "$file"
}

gbuffer=("$(run gbuffer-factors sphere-box-1m none)" "$(run gbuffer-textured sphere-box-textured-1m none)")
shadow_map=()
for variant in "hard|" "pcf_16|--set filter=pcf --set taps=16"; do
  name=${variant%%|*}
  read -r -a sets <<<"${variant#*|}"
  shadow_map+=("$(run "opaque-$name" foliage-20k shadow_map ${sets[@]+"${sets[@]}"} --opaque)")
  shadow_map+=("$(run "materials-$name" foliage-20k shadow_map ${sets[@]+"${sets[@]}"})")
done

python3 - "${gbuffer[@]}" -- "${shadow_map[@]}" <<'EOF'
import json, sys
args = sys.argv[1:]
gbuffer, shadow_map = args[:args.index("--")], args[args.index("--") + 1:]
load = lambda f: json.load(open(f))
passes = lambda r: {p["label"]: p["median_ms"] for p in r["passes"]}
# The opaque frame's passes of one stage, over both lights (the translucent layers' own are
# summed apart: every label under translucent).
pick = lambda r, stage: sum(v for k, v in passes(r).items() if k.startswith(f"shadow_map/{stage}/"))
layers = lambda r: sum(v for k, v in passes(r).items() if k.startswith("translucent"))

factors, textured = map(load, gbuffer)
print(f"\nG-buffer, sphere-box-1m at {factors['width']}x{factors['height']}, {factors['device']}, {factors['timing_source']}, median of {factors['frames']} frames\n")
print("| ground | gbuffer ms | frame ms |")
print("|---|---:|---:|")
for name, r in [("factors", factors), ("1024² texture", textured)]:
    print(f"| {name} | {passes(r)['gbuffer']:.2f} | {r['frame']['median_ms']:.2f} |")
print(f"\ntextured / factors: gbuffer {passes(textured)['gbuffer'] / passes(factors)['gbuffer']:.2f}×, frame {textured['frame']['median_ms'] / factors['frame']['median_ms']:.2f}×")

print("\nshadow_map on foliage-20k (40 000 leaf triangles, two panes; sun and rect light), per frame, both lights\n")
print("| variant | casters ms | × opaque | transmittance map ms | × opaque casters | lookup ms | translucent layers ms | frame ms | × opaque |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for opaque_file, materials_file in zip(shadow_map[::2], shadow_map[1::2]):
    opaque, materials = load(opaque_file), load(materials_file)
    name = materials_file.rsplit("/", 1)[1][len("materials-"):-5].replace("_", " ")
    map_ms = sum(pick(materials, s) for s in ["nearest_translucent", "transmittance", "nearest_transmittance"])
    for label, r in [(f"{name}, opaque", opaque), (f"{name}, cut-outs + panes", materials)]:
        casters = pick(r, "casters")
        t = map_ms if r is materials else 0.0
        frame = r["frame"]["median_ms"]
        print(f"| {label} | {casters:.2f} | {casters / pick(opaque, 'casters'):.2f} | {t:.2f} | {t / pick(opaque, 'casters'):.2f} | {pick(r, 'lookup'):.2f} | {layers(r):.2f} | {frame:.2f} | {frame / opaque['frame']['median_ms']:.2f} |")
EOF
