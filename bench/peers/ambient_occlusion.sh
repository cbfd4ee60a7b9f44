#!/usr/bin/env bash
# Issue 28: penumbra's ambient-occlusion truth (`--ao reference`) must agree with Mitsuba 3's
# constant environment emitter (radiance = ρ · A · AO) on scenes the AO work was not tuned on,
# within 1 % median. This measures that agreement per pixel.
#
# 1. Exports each built-in scene as .glb and removes its lights (bench/peers/mitsuba/
#    strip_lights.py: punctual lights, emissive meshes, the area lights' nodes), so that a sky
#    of radiance A is the only light in both engines and each image is ρ · A · AO.
# 2. penumbra: `render --ambient A --ao reference --technique reference --set points=traced`,
#    its CPU tracer tracing its own primary rays over the pixel's square (box filter), PEN_SPP
#    camera samples × AO_SAMPLES / PEN_SPP cosine-weighted AO rays each, seeds 1 and 2, and its
#    depth AOV (which pixels hit a surface). With no light in the scene and --ambient given,
#    penumbra adds no default sun.
# 3. Mitsuba 3.9.1 (PyPI, in a venv under $OUT; llvm_ad_rgb with Debian's libLLVM 19):
#    bench/peers/mitsuba/render.py --constant A, the `direct` integrator with a `constant`
#    emitter, hidden from the camera so the background is black as in penumbra, box filter.
#    The compared estimator samples the BSDF only (cosine-weighted, as penumbra's AO) at
#    MITSUBA_SPP, seeds 1 and 2; a check samples the emitter only (uniform directions on the
#    sphere: a different estimator of the same integral) at MITSUBA_EMITTER_SPP, seed 1.
# 4. bench/peers/mitsuba/compare_ao.py prints the Markdown tables: per pixel the relative
#    luminance difference |p − m| / m (median, 90th percentile), its signed mean and the RGB
#    RMSE, each engine's own noise (seed 1 against seed 2), and both engines' times.
# Times are each process's wall clock (penumbra's includes the scene load, BVH build and device
# start; Mitsuba's the scene load and a 1-spp warm-up), and for Mitsuba also its render alone
# less the JIT compile it triggered.
#
# Usage: bench/peers/ambient_occlusion.sh
#   env: SCENES (default "area-light mesh-on-plane-loop3 cornell:4"), SIZE (96), AMBIENT (1),
#        PEN_SPP (16), AO_SAMPLES (4096), MITSUBA_SPP (16384), MITSUBA_EMITTER_SPP (16384),
#        OUT (out/bench/ambient-occlusion)
# A scene written NAME:K takes K times every sample count (AO_SAMPLES and both Mitsuba spp):
# inside the Cornell box the sky shows only through the open front, AO is small and its
# relative noise large, so it needs more rays for the same relative error. Keep K a power of 4:
# Mitsuba's stratified sampler rounds spp up to a square.
# It runs target/release/penumbra as it is when it exists (rebuild it after changing the code,
# or set BUILD=1), and builds it only when it does not.
set -euo pipefail
cd "$(dirname "$0")/../.."
scenes=${SCENES:-area-light mesh-on-plane-loop3 cornell:4}
size=${SIZE:-96}
ambient=${AMBIENT:-1}
pen_spp=${PEN_SPP:-16}
ao_samples=${AO_SAMPLES:-4096}
mit_spp=${MITSUBA_SPP:-16384}
mit_emitter_spp=${MITSUBA_EMITTER_SPP:-16384}

# Mesa's lavapipe (penumbra's device here) and the libLLVM that Dr.Jit's llvm backend loads.
extra_packages=(libllvm19)
source scripts/setup.sh
out=${OUT:-out/bench/ambient-occlusion}
mkdir -p "$out"
out=$(cd "$out" && pwd)
here=$(pwd)/bench/peers/mitsuba
penumbra=${CARGO_TARGET_DIR:-target}/release/penumbra
if [ -n "${BUILD:-}" ] || [ ! -x "$penumbra" ]; then
  cargo build --release --quiet -p penumbra-cli
fi

if [ ! -x "$out/venv/bin/python" ]; then
  python3 -m venv "$out/venv"
  "$out/venv/bin/pip" install --quiet -r "$here/requirements.txt"
fi
py="$out/venv/bin/python"

runs="$out/runs.jsonl"
: >"$runs"
now() { date +%s.%N; }
record() { # json: one line of runs.jsonl, render.py's output merged with the fields here
  python3 -c 'import json,sys; r=json.loads(sys.argv[1] or "{}"); r.update(json.loads(sys.argv[2])); print(json.dumps(r))' \
    "${2:-}" "$1" >>"$runs"
}

mitsuba() { # label spp emitter_samples bsdf_samples seed (and $scene, $glb)
  local img="$out/$scene-mitsuba-e$3b$4-$5.exr" t0 json wall
  t0=$(now)
  json=$(cd "$here" && "$py" render.py "$glb" --constant "$ambient" --size "$size" --spp "$2" --warmup-spp 1 \
    --emitter-samples "$3" --bsdf-samples "$4" --sampler stratified --seed "$5" --out "$img")
  wall=$(python3 -c "print($(now) - $t0)")
  record "{\"scene\": \"$scene\", \"engine\": \"mitsuba\", \"label\": \"$1, $2 spp\", \"seed\": $5, \"image\": \"$img\", \"wall_s\": $wall}" "$json"
  echo "$scene: Mitsuba $1 $2 spp seed $5, ${wall%.*} s" >&2
}

for entry in $scenes; do
  scene=${entry%%:*} k=1
  [ "$entry" = "$scene" ] || k=${entry#*:}
  glb="$out/$scene.glb"
  "$penumbra" scene export "$scene" --out "$out/$scene-lit.glb"
  python3 "$here/strip_lights.py" "$out/$scene-lit.glb" "$glb"
  for seed in 1 2; do
    img="$out/$scene-penumbra-$seed.exr" depth="$out/$scene-penumbra-$seed-depth.exr"
    t0=$(now)
    "$penumbra" render --scene "$glb" --ambient "$ambient" --ao reference --set ao.samples="$((k * ao_samples))" \
      --technique reference --set points=traced --spp "$pen_spp" --seed "$seed" \
      --width "$size" --height "$size" --out "$img" --aov depth="$depth"
    wall=$(python3 -c "print($(now) - $t0)")
    record "{\"scene\": \"$scene\", \"engine\": \"penumbra\", \"label\": \"$pen_spp spp × $((k * ao_samples / pen_spp)) AO rays\", \"seed\": $seed, \"image\": \"$img\", \"depth\": \"$depth\", \"wall_s\": $wall}"
    echo "$scene: penumbra seed $seed, ${wall%.*} s" >&2
  done
  mitsuba "BSDF sampling" "$((k * mit_spp))" 0 1 1
  mitsuba "BSDF sampling" "$((k * mit_spp))" 0 1 2
  mitsuba "emitter sampling" "$((k * mit_emitter_spp))" 1 0 1
done

echo "## penumbra --ao reference against Mitsuba's constant emitter (${size}², A = $ambient; threads: penumbra all cores, Mitsuba $(grep -m1 '"threads"' "$runs" | python3 -c 'import json,sys; print(json.loads(sys.stdin.read())["threads"])'))"
echo
(cd "$here" && "$py" compare_ao.py "$runs")
