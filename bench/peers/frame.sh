#!/usr/bin/env bash
# The peer frame benchmark (issue 17, goals 1 and 2): penumbra's frame against three.js's on the
# same scene, resolution and driver. Both draw `sphere-box-N` (ground + box + a sphere of N
# triangles) at 1920×1080 on Mesa's llvmpipe: penumbra through lavapipe (Vulkan), three.js in
# headless Chromium through ANGLE on Mesa's EGL (bench/peers/threejs; it refuses any renderer but
# llvmpipe). three.js reads the glTF file that `penumbra scene export` writes of the same scene.
# Rows: the unshadowed frame on sphere-box-100k and sphere-box-1m (sun), and on the 1M scenes
# under a sun and a point light (sphere-box-point-1m, skipped with a note where this build's
# `penumbra scene list` does not have it) also shadow_map hard (its defaults) and PCF 16
# (filter=pcf taps=16), against THREE.BasicShadowMap and THREE.PCFShadowMap; shadow maps 2048²
# (a cube face for the point light) in both.
# Runs are interleaved (penumbra, three.js, penumbra, three.js, …), each pair on one row, R
# times; a cell is the median over the repeats of each run's median frame. penumbra's frame is
# the sum of its passes' GPU timestamps; three.js's is performance.now() around render() and a
# 1-pixel readPixels (see bench/peers/README.md).
# Prints a Markdown table with the ratio penumbra / three.js and each engine's shadowed frame
# over its own unshadowed one; JSON, logs and one PNG per three.js variant stay in $OUT
# (default out/bench/peers-frame).
# Usage: bench/peers/frame.sh [repeats] [frames] [warm-up] [seconds per run]
set -euo pipefail
cd "$(dirname "$0")/../.."
repeats=${1:-3}
frames=${2:-10}
warmup=${3:-2}
limit=${4:-900}
source bench/setup.sh
bench_setup peers-frame

threejs=bench/peers/threejs
if [ ! -x /usr/bin/chromium ]; then
  apt-get install -y chromium
fi
command -v node >/dev/null || { echo "error: bench/peers needs Node.js 20 or newer (node, npm)" >&2; exit 1; }
if [ ! -d "$threejs/node_modules" ]; then
  (cd "$threejs" && npm ci --no-audit --no-fund)
fi

scenes=(sphere-box-100k sphere-box-1m)
listed=$("$penumbra" scene list 2>&1)
if [[ $listed == *sphere-box-point-N* ]]; then
  scenes+=(sphere-box-point-1m)
else
  echo "note: this penumbra has no sphere-box-point-N scenes yet; the point-light rows are skipped" >&2
fi
for scene in "${scenes[@]}"; do
  "$penumbra" scene export "$scene" --out "$out/$scene.glb" 2>"$out/$scene.export.log"
done

# name|penumbra technique and --set arguments|three.js variant
variants=("none|none|none" "hard|shadow_map|basic" "pcf 16|shadow_map filter=pcf taps=16|pcf")

# One penumbra run: $1 file stem, $2 scene, $3 technique, $4.. --set values.
run_penumbra() {
  local stem=$1 scene=$2 technique=$3 sets=()
  shift 3
  for s in "$@"; do sets+=(--set "$s"); done
  rm -f "$stem.json"
  timeout "$limit" "$penumbra" bench --scene "$scene" --technique "$technique" "${sets[@]}" --width 1920 --height 1080 \
    --frames "$frames" --warmup "$warmup" --json "$stem.json" >"$stem.log" 2>&1 || { [ $? -eq 124 ] && echo "error: timeout after ${limit} s" >>"$stem.log"; } || true
}

# One three.js run: $1 file stem, $2 scene, $3 variant, $4 folder for its PNG (or "").
run_threejs() {
  local stem=$1 scene=$2 variant=$3 png=() status=0
  [ -n "$4" ] && png=(--png-dir "$4")
  rm -f "$stem.json"
  timeout "$limit" node "$threejs/run.js" --glb "$out/$scene.glb" --variants "$variant" --frames "$frames" --warmup "$warmup" \
    --timeout-s "$limit" --json "$stem.json" "${png[@]}" >/dev/null 2>"$stem.log" || status=$?
  [ "$status" -eq 124 ] && echo "error: timeout after ${limit} s" >>"$stem.log"
  if grep -q "not Mesa's llvmpipe" "$stem.log"; then
    cat "$stem.log" >&2
    exit 1
  fi
}

entries=()
for ((r = 1; r <= repeats; r++)); do
  for scene in "${scenes[@]}"; do
    for v in "${variants[@]}"; do
      IFS='|' read -r name technique threejs_variant <<<"$v"
      [ "$scene" = sphere-box-100k ] && [ "$name" != none ] && continue
      slug=${name// /}
      read -r -a words <<<"$technique"
      run_penumbra "$out/penumbra-$scene-$slug-r$r" "$scene" "${words[@]}"
      png=""
      [ "$r" -eq 1 ] && png="$out/png/$scene"
      run_threejs "$out/threejs-$scene-$slug-r$r" "$scene" "$threejs_variant" "$png"
      entries+=("$scene|$name|$threejs_variant|$out/penumbra-$scene-$slug-r$r|$out/threejs-$scene-$slug-r$r")
    done
  done
done

python3 - "$out/summary.json" "$repeats" "${entries[@]}" <<'PY'
import json, os, statistics, sys

def load(stem, engine):
    """(median ms, device, passes) of one run, or (error line, None, None)."""
    if os.path.exists(stem + ".json"):
        r = json.load(open(stem + ".json"))
        if engine == "penumbra":
            return float(r["frame"]["median_ms"]), r["device"], {p["label"]: p["median_ms"] for p in r["passes"]}
        (v,) = r["variants"].values()
        return float(v["median_ms"]), f'{r["renderer"]}, Chromium {r["browser"]}, three r{r["three"]}', None
    lines = open(stem + ".log").read().strip().splitlines() if os.path.exists(stem + ".log") else []
    errors = [l for l in lines if l.startswith("error")]
    return (errors[-1] if errors else (lines[-1] if lines else "failed"))[:90], None, None

cells, devices = {}, {}
for entry in sys.argv[3:]:
    scene, name, threejs_variant, penumbra_stem, threejs_stem = entry.split("|")
    cell = cells.setdefault((scene, name), {"threejs_variant": threejs_variant, "penumbra": [], "threejs": [], "passes": []})
    for engine, stem in (("penumbra", penumbra_stem), ("threejs", threejs_stem)):
        ms, device, passes = load(stem, engine)
        cell[engine].append(ms)
        if device:
            devices[engine] = device
        if passes:
            cell["passes"].append(passes)

def median(values):
    numbers = [v for v in values if isinstance(v, float)]
    return statistics.median(numbers) if numbers else None

def shown(values):
    m = median(values)
    if m is not None:
        return f"{m:.1f}"
    return next((v for v in values if isinstance(v, str)), "–").replace("|", "/")

def ratio(a, b):
    return f"{a / b:.2f}" if a is not None and b else "–"

summary = []
print(f"\n## Frame ms at 1920×1080, penumbra against three.js (medians of {sys.argv[2]} interleaved repeats)\n")
print(f"- penumbra: {devices.get('penumbra', '?')}")
print(f"- three.js: {devices.get('threejs', '?')}\n")
print("| scene | what | penumbra ms | three.js ms | penumbra / three.js | penumbra shadow / own none | three.js shadow / own none | penumbra passes (ms) |")
print("|---|---|---:|---:|---:|---:|---:|---|")
for (scene, name), cell in cells.items():
    p, t = median(cell["penumbra"]), median(cell["threejs"])
    none = cells.get((scene, "none"), {})
    p0, t0 = median(none.get("penumbra", [])), median(none.get("threejs", []))
    overhead = (ratio(p, p0), ratio(t, t0)) if name != "none" else ("–", "–")
    passes = " · ".join(f"{label} {statistics.median(run[label] for run in cell['passes']):.0f}" for label in cell["passes"][0]) if cell["passes"] else ""
    what = {"none": "none", "hard": "hard (shadow_map / BasicShadowMap)", "pcf 16": "PCF 16 (filter=pcf taps=16 / PCFShadowMap)"}[name]
    print(f"| {scene} | {what} | {shown(cell['penumbra'])} | {shown(cell['threejs'])} | {ratio(p, t)} | {overhead[0]} | {overhead[1]} | {passes} |")
    summary.append({"scene": scene, "what": name, "threejs_variant": cell["threejs_variant"], "penumbra_ms": cell["penumbra"], "threejs_ms": cell["threejs"],
                    "penumbra_median_ms": p, "threejs_median_ms": t})
json.dump({"devices": devices, "rows": summary}, open(sys.argv[1], "w"), indent=2)
PY
