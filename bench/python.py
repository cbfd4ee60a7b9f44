"""What the Python module costs over the engine (issue 27): the per-call overhead of
Renderer.render over the bare native frame and readback (Frame.render_ms), with a fresh Renderer
per call as the contrast, at 256x256 and 1920x1080; and a sweep's cells per minute in-process
and on a local Ray cluster.

    python bench/python.py [--frames N] [--ray-cpus N]
"""

import argparse
import statistics
import time

import penumbra


def overhead(scene, technique, width, height, frames):
    r = penumbra.Renderer(scene, width=width, height=height)
    r.render(technique)  # builds the technique and compiles its shaders
    calls, bare = [], []
    for _ in range(frames):
        started = time.perf_counter()
        frame = r.render(technique)
        calls.append((time.perf_counter() - started) * 1e3)
        bare.append(frame.render_ms)
    fresh = []
    for _ in range(max(2, frames // 4)):
        started = time.perf_counter()
        penumbra.Renderer(scene, width=width, height=height).render(technique)
        fresh.append((time.perf_counter() - started) * 1e3)
    call, frame_ms = statistics.median(calls), statistics.median(bare)
    print(
        f"{technique:<14} {width}x{height}: call {call:8.2f} ms, bare frame {frame_ms:8.2f} ms, "
        f"overhead {call - frame_ms:6.2f} ms ({100 * (call - frame_ms) / frame_ms:5.2f} %); "
        f"a fresh Renderer per call {statistics.median(fresh):8.2f} ms"
    )


def cells_per_minute(grid, executor):
    started = time.perf_counter()
    rows = penumbra.sweep(grid, executor=executor)
    took = time.perf_counter() - started
    failed = [r for r in rows if r["error"]]
    assert not failed, failed[0]["error"]
    print(f"sweep {executor or 'in-process':<10}: {len(rows)} cells in {took:6.1f} s, {60 * len(rows) / took:6.1f} cells/minute")
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=12)
    parser.add_argument("--ray-cpus", type=int, default=2)
    args = parser.parse_args()
    scene = penumbra.Scene.builtin("columns")
    for technique in ("none", "shadow_map"):
        for width, height in ((256, 256), (1920, 1080)):
            overhead(scene, technique, width, height, args.frames)
    grid = dict(
        scenes=["columns", "spot-room"],
        techniques=["shadow_map", "shadow_volume"],
        params={"shadow_map": [{"filter": f} for f in ("none", "pcf", "pcss", "vsm")]},
        width=128,
    )
    local = cells_per_minute(grid, None)
    import ray

    ray.init(num_cpus=args.ray_cpus, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = cells_per_minute(grid, "ray")
    finally:
        ray.shutdown()
    same = [{k: v for k, v in r.items() if k != "frame_ms"} for r in local] == [{k: v for k, v in r.items() if k != "frame_ms"} for r in on_ray]
    print(f"rows equal in every metric: {same}")


if __name__ == "__main__":
    main()
