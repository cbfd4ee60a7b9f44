#!/usr/bin/env bash
# Issue 17, goal 3: the reference (`reference points=traced`) against Mitsuba 3's llvm `direct`
# integrator at equal radiance RMSE, on the built-in `area-light` scene at 256².
#
# 1. Exports area-light as .glb; bench/peers/mitsuba/render.py turns it into a Mitsuba scene
#    (Mitsuba from PyPI, pinned in bench/peers/mitsuba/requirements.txt, in a venv under $OUT;
#    DRJIT_LIBLLVM_PATH points at Debian's libLLVM).
# 2. Checks that penumbra-trace's `render_traced` example writes the image `penumbra render
#    --technique reference --set points=traced` writes (it is the function the technique calls),
#    and that the two engines converge to the same image: the RMSE between their high-sample
#    renders against what their noise alone explains.
# 3. Renders the truth with penumbra (seeds 1 and 2, TRUTH_SPP × TRUTH_LS; the sweeps use seed 0).
#    Its own noise is taken out of every RMSE: RMSE² − t², t² = RMSE(truth, truth2)² / 2.
# 4. Sweeps penumbra's --spp × light_samples and Mitsuba's spp (emitter_samples=1,
#    bsdf_samples=0, stratified sampler: pure emitter sampling, as penumbra; and Mitsuba's
#    defaults emitter_samples=bsdf_samples=1 (MIS) with the independent sampler; that kernel
#    needs libLLVM 16 or later: apt-get install -y libllvm19), interleaved, each run
#    timed REPEAT times after a warm-up in its own process (median). Times are the render alone:
#    penumbra's excludes the scene load and BVH build (timed around render_traced), Mitsuba's the
#    scene load and the JIT compile (a warm-up render with the same spp and seed first).
# 5. Prints the Markdown tables: every run's time and RMSE, and the time each penumbra setting
#    needs to reach each Mitsuba run's RMSE (log-log interpolation) and the ratio.
# Both engines use every core (rayon's and Dr.Jit's default thread counts, printed).
#
# Usage: bench/peers/reference.sh [repeats]     (env: SIZE, TRUTH_SPP, TRUTH_LS, QUICK=1)
set -euo pipefail
cd "$(dirname "$0")/../.."
repeat=${1:-3}
size=${SIZE:-256}
truth_spp=${TRUTH_SPP:-1024}
truth_ls=${TRUTH_LS:-4}
source bench/setup.sh
bench_setup reference
out=$(cd "$out" && pwd)
here=$(pwd)/bench/peers/mitsuba

if [ ! -x "$out/venv/bin/python" ]; then
  python3 -m venv "$out/venv"
  "$out/venv/bin/pip" install --quiet -r "$here/requirements.txt"
fi
py="$out/venv/bin/python"
cargo build --release --quiet -p penumbra-trace --example render_traced
tracer=${CARGO_TARGET_DIR:-target}/release/examples/render_traced

glb="$out/area-light.glb"
"$penumbra" scene export area-light --out "$glb"

pen() { # spp light_samples seed out [repeat]
  "$tracer" --scene area-light --size "$size" --spp "$1" --light-samples "$2" --seed "$3" --repeat "${5:-1}" --out "$4"
}
mit() { # spp emitter_samples bsdf_samples sampler seed out [repeat]
  (cd "$here" && "$py" render.py "$glb" --size "$size" --spp "$1" --emitter-samples "$2" --bsdf-samples "$3" \
    --sampler "$4" --seed "$5" --out "$6" --repeat "${7:-1}")
}
rmse() { (cd "$here" && "$py" compare.py rmse "$glb" "$size" "$1" "$2"); }

echo "## Checks"
echo
"$penumbra" render --scene area-light --technique reference --set points=traced --set light_samples=4 --spp 4 \
  --width "$size" --height "$size" --seed 0 --out "$out/cli.exr" 2>/dev/null
pen 4 4 0 "$out/example.pfm" >/dev/null
echo "- penumbra render (CLI) against the render_traced example, 4 spp × 4 light samples: RMSE $(rmse "$out/cli.exr" "$out/example.pfm")"

echo "- truth: penumbra $truth_spp spp × $truth_ls light samples, seed 1: $(pen "$truth_spp" "$truth_ls" 1 "$out/truth.pfm")"
pen "$truth_spp" "$truth_ls" 2 "$out/truth2.pfm" >/dev/null
echo "- penumbra truth against penumbra at seed 2 (the same settings): RMSE $(rmse "$out/truth.pfm" "$out/truth2.pfm") (√2 × the truth's own error)"
mit_truth_spp=${MITSUBA_TRUTH_SPP:-1024}  # a square: the stratified sampler rounds up to one
echo "- Mitsuba $mit_truth_spp spp (stratified, 1 emitter sample, seed 1): $(mit "$mit_truth_spp" 1 0 stratified 1 "$out/mitsuba-truth.exr")"
mit "$mit_truth_spp" 1 0 stratified 2 "$out/mitsuba-truth2.exr" >/dev/null
echo "- Mitsuba against Mitsuba at seed 2: RMSE $(rmse "$out/mitsuba-truth.exr" "$out/mitsuba-truth2.exr")"
echo "- penumbra against Mitsuba: $(cd "$here" && "$py" compare.py agree "$glb" "$size" "$out/truth.pfm" "$out/truth2.pfm" "$out/mitsuba-truth.exr" "$out/mitsuba-truth2.exr")"
echo

runs="$out/runs.jsonl"
: >"$runs"
record() { # engine group setting image json
  python3 -c 'import json,sys; r=json.loads(sys.argv[5]); r.update(engine=sys.argv[1], group=sys.argv[2], setting=sys.argv[3], image=sys.argv[4]); print(json.dumps(r))' \
    "$1" "$2" "$3" "$4" "$5" >>"$runs"
}
if [ -n "${QUICK:-}" ]; then
  pen_runs=("16:1 16:4" "64:1 64:4"); mit_spp=(16 64)
else
  pen_runs=("16:1 16:4 16:16" "64:1 64:4 64:16" "256:1 256:4" ""); mit_spp=(16 64 256 1024)
fi
# Interleaved: each Mitsuba spp, then one row of penumbra settings.
for i in "${!mit_spp[@]}"; do
  s=${mit_spp[$i]}
  f="$out/mitsuba-e1b0-$s.exr"
  record mitsuba "emitter" "$s spp, emitter_samples=1 bsdf_samples=0, stratified" "$f" "$(mit "$s" 1 0 stratified 0 "$f" "$repeat")"
  f="$out/mitsuba-e1b1-$s.exr"
  record mitsuba "mis" "$s spp, emitter_samples=1 bsdf_samples=1, independent" "$f" "$(mit "$s" 1 1 independent 0 "$f" "$repeat")"
  for run in ${pen_runs[$i]:-}; do
    ps=${run%:*} ls=${run#*:}
    f="$out/penumbra-$ps-$ls.pfm"
    record penumbra "light_samples=$ls" "$ps spp × light_samples=$ls" "$f" "$(pen "$ps" "$ls" 0 "$f" "$repeat")"
  done
done
echo "## Runs ($size², area-light; threads: penumbra $(grep -m1 penumbra "$runs" | python3 -c 'import json,sys; print(json.loads(sys.stdin.read())["threads"])'), Mitsuba $(grep -m1 mitsuba "$runs" | python3 -c 'import json,sys; print(json.loads(sys.stdin.read())["threads"])'))"
echo
(cd "$here" && "$py" compare.py table "$glb" "$size" "$out/truth.pfm" "$out/truth2.pfm" "$runs")
