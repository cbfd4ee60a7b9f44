#!/usr/bin/env bash
# Memory per technique (issue 26): every technique of the registry, at its defaults, on
# `sphere-box-N` (ground + box + a sphere of N triangles, under a sun) at 640×360, built and
# one frame rendered: the process's peak resident set and the most GPU memory (buffers and
# textures) wgpu held, from `bench --json` (`peak_resident_bytes`, `peak_gpu_bytes`), and the
# wall time of the run; a technique that refuses a size shows its error below the table. Then
# the reference BVH's bytes per triangle (`bench rays`). On lavapipe the GPU's memory is host
# memory, so the resident set holds it too.
# Prints Markdown; JSON and logs stay in $OUT (default out/bench/memory).
# Usage: bench/memory.sh [SIZE...] (default 100k 1m 5m)
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/setup.sh
bench_setup memory
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(100k 1m 5m)
techniques=$("$penumbra" techniques --json | python3 -c 'import json,sys; print(" ".join(t["name"] for t in json.load(sys.stdin)))')

header="| technique |" rule="|---|"
for n in "${sizes[@]}"; do header+=" sphere-box-$n: RSS MiB, GPU MiB, s |"; rule+="---|"; done
echo "$header"
echo "$rule"
refusals=()
for t in $techniques; do
  row="| $t |"
  for n in "${sizes[@]}"; do
    file="$out/$t-$n.json" log="$out/$t-$n.log"
    rm -f "$file"
    start=$(date +%s.%N)
    # cache=off: light_map bakes (and holds its bake) instead of loading an earlier one.
    sets=()
    [ "$t" = light_map ] && sets=(--set cache=off)
    if "$penumbra" bench --scene "sphere-box-$n" --technique "$t" "${sets[@]}" --width 640 --height 360 \
      --frames 1 --warmup 0 --json "$file" >/dev/null 2>"$log"; then
      seconds=$(python3 -c "print('%.0f' % ($(date +%s.%N) - $start))")
      row+=" $(python3 -c 'import json,sys; r = json.load(open(sys.argv[1])); print("%.0f, %.0f" % (r["peak_resident_bytes"] / 2**20, r["peak_gpu_bytes"] / 2**20))' "$file"), $seconds |"
    else
      refusals+=("$t on sphere-box-$n: $(grep -m1 '^error:' "$log" || tail -1 "$log")")
      row+=" refused (${#refusals[@]}) |"
    fi
  done
  echo "$row"
done
echo
for i in "${!refusals[@]}"; do echo "$((i + 1)). ${refusals[$i]}"; done
echo
for n in "${sizes[@]}"; do
  "$penumbra" bench rays --scene "sphere-box-$n" --no-gpu --width 64 --height 64 --seconds 0.1 | head -1
done
