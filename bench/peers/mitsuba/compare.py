"""Radiance RMSE between renders of penumbra and Mitsuba, and the equal-error table.

  python compare.py rmse GLB SIZE A B      prints the RMSE of image A against image B
  python compare.py agree GLB SIZE P P2 M M2  how far two engines' converged images differ
                                             beyond their noise (P2, M2: the same at another seed)
  python compare.py table GLB SIZE TRUTH TRUTH2 RUNS.jsonl   prints reference.sh's Markdown tables

Images are .exr (read with Mitsuba's Bitmap) or .pfm (penumbra-trace's render_traced example).
The RMSE is over every colour channel of every pixel except those whose square overlaps a rect
light seen from behind: penumbra's camera rays pass through the back of a one-sided emitter (a
rasteriser culls it, glTF single-sided), Mitsuba's stop there (black), so those pixels differ by
convention, not by noise. On `area-light` at 256² that strip is about 0.2 % of the pixels.
"""

import json
import math
import sys

import numpy as np

import render  # noqa: F401  (sets DRJIT_LIBLLVM_PATH and the variant)
import mitsuba as mi


def read_image(path):
    if path.endswith(".pfm"):
        with open(path, "rb") as f:
            if f.readline().strip() != b"PF":
                sys.exit(f"{path}: not an RGB PFM")
            width, height = map(int, f.readline().split())
            scale = float(f.readline())
            data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
        return data.reshape(height, width, 3)[::-1].astype(np.float64)
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def back_of_light_mask(glb, size):
    """True where the pixel's square overlaps a rect light's back (8×8 points per pixel, then
    one pixel of dilation)."""
    doc, _ = render.read_glb(glb)
    cam = render.camera_of(doc)
    tan = math.tan(cam["yfov"] / 2)
    mask = np.zeros((size, size), dtype=bool)
    sub = (np.arange(8) + 0.5) / 8
    xs = (np.arange(size)[:, None] + sub[None, :]).ravel()
    px, py = np.meshgrid(xs, xs)
    for node in doc["nodes"]:
        area = node.get("extras", {}).get("penumbra_area_light")
        if area is None or area["shape"] != "rect":
            continue
        u, v, c = (np.array(area[k], dtype=float) for k in ("u_half", "v_half", "center"))
        normal = np.cross(u, v)
        if np.dot(cam["eye"] - c, normal) >= 0:
            continue  # the camera sees its emitting side: both renderers show it
        corners = [c - u - v, c + u - v, c + u + v, c - u + v]
        image = []
        for p in corners:
            d = p - cam["eye"]
            z = np.dot(d, cam["forward"])
            x = np.dot(d, cam["right"]) / (z * tan)
            y = np.dot(d, cam["up"]) / (z * tan)
            image.append(((x + 1) / 2 * size, (1 - y) / 2 * size))
        inside = np.ones(px.shape, dtype=bool)
        sign = None
        for (x0, y0), (x1, y1) in zip(image, image[1:] + image[:1]):
            side = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)
            s = np.sign(np.sum(side))
            sign = s if sign is None else sign
            inside &= side * sign >= 0
        hit = inside.reshape(size, 8, size, 8).any(axis=(1, 3))
        grown = hit.copy()
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                grown |= np.roll(np.roll(hit, dy, axis=0), dx, axis=1)
        mask |= grown
    return mask


def rmse(a, b, excluded):
    keep = ~excluded
    return float(np.sqrt(np.mean((a[keep] - b[keep]) ** 2)))


def log_interp_time(points, target):
    """Time at RMSE `target` on the log-log time-vs-RMSE polyline through `points`
    [(time, rmse)], extended along its end segments; also whether `target` is in range."""
    pts = sorted((math.log(e), math.log(t)) for t, e in points)
    if len(pts) < 2:
        return float("nan"), False
    x = math.log(target)
    i = 0
    while i < len(pts) - 2 and x > pts[i + 1][0]:
        i += 1
    (x0, y0), (x1, y1) = pts[i], pts[i + 1]
    return math.exp(y0 + (y1 - y0) * (x - x0) / (x1 - x0)), pts[0][0] <= x <= pts[-1][0]


def table(glb, size, truth_path, truth2_path, runs_path):
    truth = read_image(truth_path)
    excluded = back_of_light_mask(glb, size)
    # The truth's own variance, from a second truth with another seed, is taken out of each
    # squared error: E[(x − t)²] = err(x)² + var(t).
    truth_var = rmse(truth, read_image(truth2_path), excluded) ** 2 / 2
    runs = [json.loads(line) for line in open(runs_path) if line.strip()]
    groups = {}
    for run in runs:
        raw = rmse(read_image(run["image"]), truth, excluded)
        run["raw"] = raw
        run["rmse"] = math.sqrt(max(raw * raw - truth_var, 1e-30))
        run["ms"] = float(np.median(run["render_ms"]))
        groups.setdefault((run["engine"], run["group"]), []).append(run)
    print(f"Truth: {truth_path}, its own RMSE {math.sqrt(truth_var):.6f} taken out of every RMSE below; "
          f"{int(excluded.sum())} of {size * size} pixels left out (the light's back).\n")
    print("| engine | setting | render ms (median) | min | radiance RMSE | RMSE against the truth as is |")
    print("|---|---|---:|---:|---:|---:|")
    for run in runs:
        print(f"| {run['engine']} | {run['setting']} | {run['ms']:.1f} | {min(run['render_ms']):.1f} | {run['rmse']:.5f} | {run['raw']:.5f} |")
    mitsuba = {k: v for k, v in groups.items() if k[0] == "mitsuba"}
    penumbra = {k: v for k, v in groups.items() if k[0] == "penumbra"}
    print("\nTime to reach each Mitsuba run's RMSE, interpolated on each curve's log-log time-vs-RMSE line")
    print("(* marks an extrapolation past the curve's measured range):\n")
    for (_, mgroup), mruns in sorted(mitsuba.items()):
        header = ["Mitsuba RMSE", f"Mitsuba {mgroup} ms"]
        names = sorted(penumbra)
        header += [f"penumbra {g} ms" for _, g in names] + [f"ratio {g}" for _, g in names]
        print("| " + " | ".join(header) + " |")
        print("|" + "---:|" * len(header))
        for m in sorted(mruns, key=lambda r: -r["rmse"]):
            cells = [f"{m['rmse']:.5f}", f"{m['ms']:.1f}"]
            ratios = []
            for key in names:
                t, inside = log_interp_time([(r["ms"], r["rmse"]) for r in penumbra[key]], m["rmse"])
                cells.append(f"{t:.1f}{'' if inside else '*'}")
                ratios.append(f"{t / m['ms']:.2f}{'' if inside else '*'}")
            print("| " + " | ".join(cells + ratios) + " |")
        print()


def main():
    if sys.argv[1] == "rmse":
        glb, size, a, b = sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5]
        excluded = back_of_light_mask(glb, size)
        print(f"{rmse(read_image(a), read_image(b), excluded):.6f} ({int(excluded.sum())} pixels left out)")
    elif sys.argv[1] == "agree":
        glb, size, p, p2, m, m2 = sys.argv[2], int(sys.argv[3]), *sys.argv[4:8]
        excluded = back_of_light_mask(glb, size)
        var_p = rmse(read_image(p), read_image(p2), excluded) ** 2 / 2
        var_m = rmse(read_image(m), read_image(m2), excluded) ** 2 / 2
        cross = rmse(read_image(p), read_image(m), excluded)
        rest = math.sqrt(max(cross * cross - var_p - var_m, 0.0))
        print(f"RMSE penumbra vs Mitsuba {cross:.6f}; their noise alone explains {math.sqrt(var_p + var_m):.6f} "
              f"(penumbra {math.sqrt(var_p):.6f}, Mitsuba {math.sqrt(var_m):.6f}); the rest, a systematic difference: {rest:.6f}")
    elif sys.argv[1] == "table":
        table(sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
