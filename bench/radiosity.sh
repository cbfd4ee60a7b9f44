#!/usr/bin/env bash
# The radiosity benchmark (issue 16), on `cornell`:
# 1. cost against the element count: meshing with the direct term, adaptive subdivision, the
#    form-factor set-up and the solve, for ray-cast and hemicube form factors, uniform meshes
#    (subdivide=0) and adaptive ones (the default subdivide=0.25), with the radiance error of
#    each against `reference bounces=8` (FLIP and PSNR at 128², from one `compare` run), so the
#    O(n²) growth, what adaptive subdivision saves and the two methods at equal error show;
# 2. the display frame at 1920×1080 as a ratio to the `none` frame of the same run.
# Prints Markdown tables; JSON and logs stay in $OUT (default out/bench/radiosity).
# Usage: bench/radiosity.sh [frames] [warm-up frames]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-3}
warmup=${2:-1}
source bench/setup.sh
bench_setup radiosity
scene=cornell
areas=0.0064,0.0016,0.0004

# The error of every variant against the interreflected reference, in one report.
sweeps=()
for ff in raycast hemicube; do
  for sub in 0 0.25; do
    sweeps+=(--sweep "radiosity element_area=$areas form_factors=$ff subdivide=$sub")
  done
done
"$penumbra" compare --scene "$scene" --width 128 --techniques "" --out "$out/compare" \
  --set reference.bounces=8 --set reference.bounce_samples=512 --set reference.light_samples=64 \
  "${sweeps[@]}" >"$out/compare.log" 2>&1

# The cost of each, and its display frame, from `bench` (one build each).
entries=()
"$penumbra" bench --scene "$scene" --technique none --frames "$frames" --warmup "$warmup" --json "$out/none.json" >/dev/null 2>&1
for ff in raycast hemicube; do
  for sub in 0 0.25; do
    for area in ${areas//,/ }; do
      name="$ff-$sub-$area"
      RUST_LOG=info "$penumbra" bench --scene "$scene" --technique radiosity --set form_factors=$ff \
        --set subdivide=$sub --set element_area=$area --frames "$frames" --warmup "$warmup" \
        --json "$out/$name.json" >/dev/null 2>"$out/$name.log"
      entries+=("$ff|$sub|$area|$out/$name.json|$out/$name.log")
    done
  done
done
python3 - "$out/compare/report.json" "$out/none.json" "${entries[@]}" <<'PY'
import json, re, sys
report, none = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
errors = {}
for t in report["techniques"]:
    p = {e["key"]: e["value"] for e in t["params"]}
    image, s_l = t["metrics"]["image"], t["metrics"]["visibility"]["per_light"][0]
    errors[(p["form_factors"], p["subdivide"], p["element_area"])] = (image["flip_mean"], image["psnr_linear_db"], s_l["rmse"])
none_ms = none["frame"]["median_ms"]
print(f"## radiosity on cornell, {none['device']}\n")
print("S_l RMSE is against the direct reference's S_l (the shadow edges); FLIP and PSNR are the radiance's.\n")
print("Cost of building the solution (ms, wall clock, 2 cores) and the radiance error against `reference bounces=8` (128², 512 paths a pixel):\n")
print("| form factors | subdivide | element_area m² | patches | elements | vertices | shots | mesh + direct | subdivide | FF set-up | solve | ms / shot | FLIP | PSNR dB | S_l RMSE | frame × none |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for entry in sys.argv[3:]:
    ff, sub, area, path, log = entry.split("|")
    r = json.load(open(path))
    built = {b["label"]: b["milliseconds"] for b in r.get("build", [])}
    m = re.search(r"radiosity: (\d+) patches, (\d+) elements, (\d+) vertices; (\d+) shots", open(log).read())
    patches, elements, vertices, shots = m.groups() if m else ("?",) * 4
    flip, psnr, rmse = errors.get((ff, sub, area), (float("nan"),) * 3)
    stage = lambda k: built.get(f"radiosity/{k}", float("nan"))
    print(f"| {ff} | {sub} | {area} | {patches} | {elements} | {vertices} | {shots} | {stage('mesh_direct'):.0f} | {stage('subdivide'):.0f} | "
          f"{stage('form_factor_setup'):.0f} | {stage('solve'):.0f} | {stage('solve') / max(int(shots), 1) if shots != '?' else float('nan'):.2f} | {flip:.4f} | {psnr:.1f} | {rmse:.4f} | {r['frame']['median_ms'] / none_ms:.2f} |")
print(f"\nThe `none` frame at {none['width']}x{none['height']}: {none_ms:.1f} ms (median of {none['frames']}).")
PY
