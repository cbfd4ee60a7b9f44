"""ambient_occlusion.sh's tables: penumbra's AO truth against Mitsuba's constant sky, per pixel.

  python compare_ao.py RUNS.jsonl

RUNS.jsonl has one JSON object per render: scene, engine (penumbra | mitsuba), label (which
estimator; the first Mitsuba label is the one compared at both seeds), seed, image (.exr), wall_s,
and also depth (penumbra's depth AOV) or render.py's JSON (render_ms, compile_ms_in_timed).

Both images are rho * A * AO with a black background. A pixel counts when penumbra's depth is
finite (a camera ray hit something), Mitsuba's alpha is above 0 and both luminances are
positive. "Interior" pixels are those whose every Mitsuba camera sample hit a surface (alpha
1): on a silhouette both engines average surface and black background, and penumbra's 16
camera samples estimate that coverage far more coarsely than Mitsuba's thousands, so the
silhouettes say more about antialiasing noise than about AO.

Per pixel: rel = (p - m) / m of the Rec. 709 luminance. The tables give the median and 90th
percentile of |rel|, the mean of rel (a bias shows here: noise averages out), and the RMSE of
the RGB radiance. The rows between two seeds of one engine are that engine's noise: for
independent images each difference holds both images' noise, so such a row is about sqrt(2)
times one image's error, and penumbra against Mitsuba is about sqrt(p^2 + m^2) when the two
agree. "Beyond noise" is the RMSE left after taking out what both engines' noise explains,
sqrt(max(0, RMSE^2 - var_p - var_m)) with var = RMSE(seed 1, seed 2)^2 / 2.
"""

import json
import math
import sys

import numpy as np

import render  # noqa: F401  (sets DRJIT_LIBLLVM_PATH and the variant)
import mitsuba as mi

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def read(path):
    return np.array(mi.Bitmap(path), dtype=np.float64)


def stats(p, m, keep):
    """Metrics of image p against image m (H × W × 3) over the pixels `keep`."""
    yp, ym = p[keep] @ LUMINANCE, m[keep] @ LUMINANCE
    rel = (yp - ym) / ym
    return {
        "pixels": int(keep.sum()),
        "median": float(np.median(np.abs(rel))),
        "p90": float(np.percentile(np.abs(rel), 90)),
        "mean": float(np.mean(rel)),
        "rmse": float(np.sqrt(np.mean((p[keep] - m[keep]) ** 2))),
    }


def scene_rows(runs):
    pen = {r["seed"]: r for r in runs if r["engine"] == "penumbra"}
    mits = [r for r in runs if r["engine"] == "mitsuba"]
    main_label = mits[0]["label"]
    mit = {r["seed"]: r for r in mits if r["label"] == main_label}
    others = [r for r in mits if r["label"] != main_label]
    images = {id(r): read(r["image"]) for r in runs}
    rgb = lambda r: images[id(r)][..., :3]
    s1, s2 = sorted(pen)[:2]
    depth = read(pen[s1]["depth"]).reshape(rgb(pen[s1]).shape[:2])
    alpha = images[id(mit[s1])][..., 3]
    hit = np.isfinite(depth) & (alpha > 0)
    for r in runs:
        hit &= rgb(r) @ LUMINANCE > 0
    masks = {"all": hit, "interior": hit & (alpha >= 1)}
    rows = {}
    for name, keep in masks.items():
        var_p = stats(rgb(pen[s1]), rgb(pen[s2]), keep)["rmse"] ** 2 / 2
        var_m = stats(rgb(mit[s1]), rgb(mit[s2]), keep)["rmse"] ** 2 / 2
        out = []
        for seed in (s1, s2):
            st = stats(rgb(pen[seed]), rgb(mit[seed]), keep)
            st["beyond"] = math.sqrt(max(0.0, st["rmse"] ** 2 - var_p - var_m))
            out.append((f"penumbra vs Mitsuba {main_label}, seed {seed}", st))
        # The seed averages halve each engine's variance: what is left of their difference is
        # closer to the systematic part.
        mean_p = (rgb(pen[s1]) + rgb(pen[s2])) / 2
        mean_m = (rgb(mit[s1]) + rgb(mit[s2])) / 2
        st = stats(mean_p, mean_m, keep)
        st["beyond"] = math.sqrt(max(0.0, st["rmse"] ** 2 - (var_p + var_m) / 2))
        out.append((f"penumbra vs Mitsuba {main_label}, each the mean of seeds {s1} and {s2}", st))
        for r in others:
            out.append((f"penumbra seed {r['seed']} vs Mitsuba {r['label']}", stats(rgb(pen[r["seed"]]), rgb(r), keep)))
        out.append((f"penumbra seed {s1} vs seed {s2} (its noise, ×√2)", stats(rgb(pen[s1]), rgb(pen[s2]), keep)))
        out.append((f"Mitsuba {main_label} seed {s1} vs seed {s2} (its noise, ×√2)", stats(rgb(mit[s1]), rgb(mit[s2]), keep)))
        rows[name] = out
    return rows


def percent(x):
    return f"{100 * x:.2f} %"


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    runs = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
    scenes = list(dict.fromkeys(r["scene"] for r in runs))
    verdict = []
    for name, title in (("all", "all foreground pixels"), ("interior", "interior pixels (silhouettes left out)")):
        print(f"### Relative luminance difference, {title}\n")
        print("| scene | images | pixels | median \\|rel\\| | p90 \\|rel\\| | mean rel | RGB RMSE | RMSE beyond noise |")
        print("|---|---|---:|---:|---:|---:|---:|---:|")
        for scene in scenes:
            rows = scene_rows([r for r in runs if r["scene"] == scene])[name]
            for label, st in rows:
                beyond = f"{st['beyond']:.5f}" if "beyond" in st else ""
                print(f"| {scene} | {label} | {st['pixels']} | {percent(st['median'])} | {percent(st['p90'])} "
                      f"| {st['mean'] * 100:+.3f} % | {st['rmse']:.5f} | {beyond} |")
            if name == "all":
                verdict.append((scene, rows[0][1]["median"]))
        print()
    print("### Render times\n")
    print("| scene | engine | estimator | seed | wall s (process) | Mitsuba's render s, less its JIT compile |")
    print("|---|---|---|---:|---:|---:|")
    for r in runs:
        render_s = f"{(min(r['render_ms']) - r['compile_ms_in_timed']) / 1e3:.2f}" if "render_ms" in r else ""
        print(f"| {r['scene']} | {r['engine']} | {r['label']} | {r['seed']} | {r['wall_s']:.2f} | {render_s} |")
    print()
    met = all(m < 0.01 for _, m in verdict)
    medians = ", ".join(f"{s} {percent(m)}" for s, m in verdict)
    print(f"Goal (median |rel| < 1 %, all foreground pixels, first seed): {'met' if met else 'NOT met'} ({medians}).")


if __name__ == "__main__":
    main()
