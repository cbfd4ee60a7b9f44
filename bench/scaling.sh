#!/usr/bin/env bash
# The scaling benchmark (issue 17, goal 4): every technique's default frame on `sphere-box-N`
# (ground + box + a sphere tessellated to N triangles, under a sun) against the triangle count
# (10k, 100k, 1m, 5m at 1920×1080) and against the pixel count (512², 1920×1080, 3840×2160 at
# 100k), with the log-log slope of each row (time ∝ N^slope), so growth is on the page. A
# technique whose default fails at a size shows its error there (and one over the time limit,
# `timeout`). The reference is left out (its cost is goal 3's benchmark).
# Prints Markdown tables; JSON and logs stay in $OUT (default out/bench/scaling).
# Usage: bench/scaling.sh [frames] [warm-up] [largest triangle count: 10k|100k|1m|5m] [seconds per run]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-3}
warmup=${2:-1}
largest=${3:-5m}
limit=${4:-900}
source bench/setup.sh
bench_setup scaling

counts=()
for n in 10k 100k 1m 5m; do
  counts+=("$n")
  [ "$n" = "$largest" ] && break
done
sizes=("512x512" "1920x1080" "3840x2160")
techniques=$("$penumbra" techniques --json | python3 -c 'import json,sys; print(" ".join(t["name"] for t in json.load(sys.stdin) if t["name"] != "reference"))')

# One run: $1 label, $2 technique, $3 scene, $4 width, $5 height.
run() {
  local file="$out/$1.json" log="$out/$1.log"
  rm -f "$file"
  timeout "$limit" "$penumbra" bench --scene "$3" --technique "$2" --width "$4" --height "$5" \
    --frames "$frames" --warmup "$warmup" --json "$file" >/dev/null 2>"$log" || { [ $? -eq 124 ] && echo "error: timeout after ${limit} s" >>"$log"; } || true
}

entries=()
for t in $techniques; do
  for n in "${counts[@]}"; do
    run "$t-tri-$n" "$t" "sphere-box-$n" 1920 1080
    entries+=("tri|$t|$n|$out/$t-tri-$n")
  done
  for s in "${sizes[@]}"; do
    run "$t-px-$s" "$t" "sphere-box-100k" "${s%x*}" "${s#*x}"
    entries+=("px|$t|$s|$out/$t-px-$s")
  done
done

python3 - "${entries[@]}" <<'PY'
import json, math, os, sys
rows = {}
for entry in sys.argv[1:]:
    axis, technique, size, stem = entry.split("|")
    cell = None
    if os.path.exists(stem + ".json"):
        r = json.load(open(stem + ".json"))
        cell = r["frame"]["median_ms"]
        device = r["device"]
    else:
        log = open(stem + ".log").read().strip().splitlines()
        errors = [l for l in log if l.startswith("error")]
        cell = (errors[-1] if errors else (log[-1] if log else "failed"))[:90]
    rows.setdefault(axis, {}).setdefault(technique, []).append((size, cell))

def amount(axis, size):
    if axis == "px":
        w, h = size.split("x")
        return int(w) * int(h)
    return int(size[:-1]) * (1000 if size[-1] == "k" else 1_000_000)

def slope(axis, cells):
    points = [(math.log(amount(axis, s)), math.log(c)) for s, c in cells if isinstance(c, float)]
    if len(points) < 2:
        return "–"
    mx = sum(x for x, _ in points) / len(points)
    my = sum(y for _, y in points) / len(points)
    sxx = sum((x - mx) ** 2 for x, _ in points)
    return f"{sum((x - mx) * (y - my) for x, y in points) / sxx:.2f}"

for axis, title in [("tri", "Frame ms at 1920×1080 against the triangle count"), ("px", "Frame ms on sphere-box-100k against the pixel count")]:
    if axis not in rows:
        continue
    sizes = [s for s, _ in next(iter(rows[axis].values()))]
    print(f"\n## {title}\n")
    print("| technique | " + " | ".join(sizes) + " | log-log slope |")
    print("|---|" + "---:|" * len(sizes) + "---:|")
    for technique, cells in rows[axis].items():
        shown = [f"{c:.1f}" if isinstance(c, float) else c.replace("|", "/") for _, c in cells]
        print(f"| {technique} | " + " | ".join(shown) + f" | {slope(axis, cells)} |")
PY
