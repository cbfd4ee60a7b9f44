"""A small shadow study in Python: render a frame, compare techniques with the reference, sweep
shadow-map filters, and plot error against frame time.

    python examples/python/study.py --out study       # writes study/*.png and study/report.html
    python examples/python/study.py --out study --ray # the sweep on a local Ray cluster
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt

import penumbra


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("study"))
    parser.add_argument("--width", type=int, default=160)
    parser.add_argument("--ray", action="store_true", help="run the sweep on Ray (a local cluster of 2 CPUs unless one is running)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    # One frame: radiance and S_l as arrays, a PNG for people.
    scene = penumbra.Scene.builtin("columns")
    renderer = penumbra.Renderer(scene, width=args.width)
    frame = renderer.render("shadow_map", {"filter": "pcss"})
    (args.out / "shadow_map.png").write_bytes(frame.png())
    lit = float((frame.visibility > 0.5).mean())
    print(f"shadow_map pcss: {frame.width}x{frame.height}, {100 * lit:.1f} % of pixels lit, {sum(frame.timings.values()):.2f} ms")

    # A comparison against the reference, written as the CLI writes it.
    report = penumbra.compare(scene, techniques=["shadow_map", "shadow_volume"], width=args.width, out=args.out / "compare")
    for entry in report["techniques"]:
        print(f"  {entry['label']:<16} misclassified {100 * entry['metrics']['visibility']['all_lights']['misclassified_fraction']:.3f} %")

    # A sweep: shadow-map filters and sizes on two scenes.
    grid = dict(
        scenes=["columns", "spot-room"],
        techniques=["shadow_map"],
        params={"shadow_map": [{"filter": f, "size": r} for f in ("none", "pcf", "pcss") for r in (512, 2048)]},
        width=args.width,
    )
    if args.ray:
        import ray

        if not ray.is_initialized():
            ray.init(num_cpus=2, include_dashboard=False)
    rows = penumbra.sweep(grid, executor="ray" if args.ray else None)
    failed = [row for row in rows if row["error"]]
    if failed:
        raise SystemExit(f"{len(failed)} cell(s) failed: {failed[0]['error']}")

    # Error against time, one series per scene.
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in grid["scenes"]:
        cells = [row for row in rows if row["scene"] == name]
        ax.scatter([row["frame_ms"] for row in cells], [row["visibility_rmse"] for row in cells], label=name)
        for row in cells:
            ax.annotate(f"{row['params']['filter']} {row['params']['size']}", (row["frame_ms"], row["visibility_rmse"]), fontsize=7)
    ax.set_xlabel("frame time [ms]")
    ax.set_ylabel("S_l RMSE against the reference")
    ax.set_title("shadow_map: filter and map size")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "error_vs_time.png", dpi=120)
    print(f"wrote {args.out / 'error_vs_time.png'} and {args.out / 'compare' / 'report.html'}")


if __name__ == "__main__":
    main()
