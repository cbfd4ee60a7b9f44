"""Sweeps: every scene x technique x parameter set, measured against its scene's reference.

In-process, one Renderer and one reference per scene serve all its cells. With
executor="ray" every (scene, technique) group is a Ray task and every scene's reference a Ray
task whose result the object store shares with that scene's groups; the rows come back in the
same order and with the same bits in every metric (frame times are measurements, not bits).
penumbra starts and manages no cluster: Ray runs on what ray.init() gave it (a local one when
the caller made none).
"""

import os

from . import _native

GRID_KEYS = {"scenes", "techniques", "params", "width", "height", "seed", "spp", "reference"}
METRICS = ("visibility_rmse", "visibility_mae", "misclassified", "boundary_misclassified", "flip_mean", "psnr_srgb8_db", "frame_ms")


def _checked(grid):
    """The grid with its defaults: width 256, height from the camera, seed 0, spp 1."""
    if not isinstance(grid, dict):
        raise ValueError("a sweep grid is a dict with scenes, techniques and params")
    unknown = sorted(set(grid) - GRID_KEYS)
    if unknown:
        raise ValueError(f"unknown sweep grid key(s) {', '.join(unknown)}; known keys: {', '.join(sorted(GRID_KEYS))}")
    for key in ("scenes", "techniques"):
        if not grid.get(key) or isinstance(grid[key], str):
            raise ValueError(f"the sweep grid needs {key}=[...], a non-empty list")
    params = grid.get("params") or {}
    for technique, sets in params.items():
        if technique not in grid["techniques"]:
            raise ValueError(f"params['{technique}']: '{technique}' is not among the swept techniques ({', '.join(grid['techniques'])})")
        if not isinstance(sets, list) or not all(isinstance(s, dict) for s in sets):
            raise ValueError(f"params['{technique}'] must be a list of parameter dicts")
    return {
        # (label, source): rows name a scene as the grid does; a file travels by its absolute
        # path, since a Ray worker may run in another folder.
        "scenes": [(_label(s), os.path.abspath(s) if isinstance(s, str) and os.path.exists(s) else s) for s in grid["scenes"]],
        "techniques": list(grid["techniques"]),
        "params": {t: params.get(t) or [{}] for t in grid["techniques"]},
        "width": grid.get("width", 256),
        "height": grid.get("height"),
        "seed": grid.get("seed", 0),
        "spp": grid.get("spp", 1),
        "reference": grid.get("reference") or {},
    }


def _label(scene):
    return scene if isinstance(scene, str) else scene.name_or_path


def _failed_rows(label, technique, param_sets, error):
    return [dict(scene=label, technique=technique, params=dict(p), **{m: None for m in METRICS}, error=error) for p in param_sets]


def _open(scene):
    return _native.Scene._open(scene) if isinstance(scene, str) else scene


def _renderer(scene, g):
    return _native.Renderer(_open(scene), width=g["width"], height=g["height"])


def _reference(scene, g, renderer=None):
    """The scene's reference, or the message of why there is none."""
    try:
        renderer = renderer or _renderer(scene, g)
        return _native.sweep_reference(renderer, g["reference"], spp=g["spp"], seed=g["seed"])
    except (ValueError, RuntimeError, OSError) as e:
        return str(e)


def _group(scene, technique, g, reference, renderer=None):
    """One (scene, technique) group's rows; `scene` is (label, source)."""
    label, source = scene
    param_sets = g["params"][technique]
    if isinstance(reference, str):
        return _failed_rows(label, technique, param_sets, reference)
    try:
        renderer = renderer or _renderer(source, g)
    except (ValueError, RuntimeError, OSError) as e:
        return _failed_rows(label, technique, param_sets, str(e))
    return _native.sweep_cells(renderer, reference, label, technique, param_sets, spp=g["spp"], seed=g["seed"])


def _in_process(g):
    rows = []
    for label, source in g["scenes"]:
        try:
            renderer = _renderer(source, g)
            reference = _reference(source, g, renderer)
        except (ValueError, RuntimeError, OSError) as e:
            # Every group of the scene fails with it, as on Ray (where the reference task fails).
            renderer, reference = None, str(e)
        for technique in g["techniques"]:
            rows += _group((label, source), technique, g, reference, renderer)
    return rows


def _on_ray(g):
    import ray

    # One GPU per task where the cluster has GPUs; on CPU-only clusters (lavapipe) none.
    gpus = 1 if ray.is_initialized() and ray.cluster_resources().get("GPU", 0) > 0 else 0
    reference_task = ray.remote(num_gpus=gpus)(_reference)
    group_task = ray.remote(num_gpus=gpus)(_group)
    references = [reference_task.remote(source, g) for _, source in g["scenes"]]
    groups = [group_task.remote(scene, technique, g, reference) for scene, reference in zip(g["scenes"], references) for technique in g["techniques"]]
    return [row for rows in ray.get(groups) for row in rows]


def sweep(grid, executor=None):
    """Every scene x technique x parameter set of `grid` against its scene's reference.

    grid = dict(scenes=[name or path or Scene, ...], techniques=[...],
                params={technique: [dict, ...]}, width=256, height=None, seed=0, spp=1,
                reference={reference parameters})

    Returns a list of row dicts, in grid order: scene, technique, params, visibility_rmse,
    visibility_mae, misclassified (the fraction of pixels |ΔS| > 0.5), boundary_misclassified,
    flip_mean, psnr_srgb8_db, frame_ms, and error (None, or the message of a cell that failed:
    its metrics are None and the other cells go on). executor: None (in-process) or "ray".
    """
    g = _checked(grid)
    if executor is None:
        return _in_process(g)
    if executor == "ray":
        return _on_ray(g)
    raise ValueError(f"executor must be None (in-process) or \"ray\", got {executor!r}")


def sweep_frame(grid, executor=None):
    """sweep(grid, executor) as a pandas DataFrame (pip install "penumbra[pandas]")."""
    try:
        import pandas
    except ImportError as e:
        raise ImportError("penumbra.sweep_frame needs pandas: pip install pandas") from e
    return pandas.DataFrame(sweep(grid, executor))
