"""compare() is `penumbra compare`; sweep() gives the same rows in-process and on Ray."""

import json
import pickle

import numpy as np
import pytest

import penumbra


def test_compare_is_the_cli_report_with_arrays(cli, tmp_path):
    cli("compare", "--scene", "columns", "--techniques", "shadow_map,shadow_volume", "--variant", "shadow_map filter=pcf", "--width", 64, "--out", tmp_path / "cli")
    on_disk = json.loads((tmp_path / "cli" / "report.json").read_text())
    report = penumbra.compare("columns", techniques=["shadow_map", "shadow_volume"], variants=[("shadow_map", {"filter": "pcf"})], width=64, out=tmp_path / "py")
    assert (tmp_path / "py" / "report.html").exists()
    assert [t["label"] for t in report["techniques"]] == [t["label"] for t in on_disk["techniques"]] == ["shadow_map", "shadow_volume", "shadow_map filter=pcf"]
    for ours, theirs in zip(report["techniques"], on_disk["techniques"]):
        assert ours["metrics"] == theirs["metrics"]
        images = ours["images"]
        h, w = report["height"], report["width"]
        assert images["image"].shape == (h, w, 3) and images["visibility"].shape[:2] == (h, w) and images["flip"].shape == (h, w)
        np.testing.assert_array_equal(images["difference"], images["visibility"] - report["reference"]["images"]["visibility"])
    assert report["reference"]["images"]["background"].dtype == bool
    assert report["schema"] == on_disk["schema"]


def test_compare_errors_are_the_cli_text(cli, tmp_path):
    with pytest.raises(ValueError) as raised:
        penumbra.compare("columns", techniques=["shadow_map"], sweeps=["shadow_map filter=pcf,pcf"], width=32)
    done = cli("compare", "--scene", "columns", "--techniques", "shadow_map", "--sweep", "shadow_map filter=pcf,pcf", "--out", tmp_path, check=False)
    assert "error: " + str(raised.value) == done.stderr.strip().splitlines()[-1]


GRID = dict(
    scenes=["columns", "plane-sphere"],
    techniques=["shadow_map", "shadow_volume"],
    params={"shadow_map": [{"filter": "pcf", "taps": 9}, {"filter": "blurry"}, {"filter": "pcss"}]},
    width=48,
)


def without_times(rows):
    return [{k: v for k, v in row.items() if k != "frame_ms"} for row in rows]


@pytest.fixture(scope="module")
def local_rows():
    return penumbra.sweep(GRID)


def test_a_sweep_has_a_row_per_cell_and_a_failed_cell_is_a_row(local_rows):
    assert [(r["scene"], r["technique"]) for r in local_rows] == [(s, t) for s in GRID["scenes"] for t, n in (("shadow_map", 3), ("shadow_volume", 1)) for _ in range(n)]
    bad = [r for r in local_rows if r["params"] == {"filter": "blurry"}]
    assert len(bad) == 2 and all("filter" in r["error"] and "blurry" in r["error"] and r["visibility_rmse"] is None for r in bad)
    good = [r for r in local_rows if r["error"] is None]
    assert len(good) == 6 and all(0 <= r["misclassified"] <= 1 and r["frame_ms"] > 0 and r["flip_mean"] >= 0 for r in good)


def test_a_sweep_grid_is_checked():
    with pytest.raises(ValueError, match="unknown sweep grid key"):
        penumbra.sweep(dict(GRID, colour="red"))
    with pytest.raises(ValueError, match="'ray_traced' is not among the swept techniques"):
        penumbra.sweep(dict(GRID, params={"ray_traced": [{}]}))
    with pytest.raises(ValueError, match="executor must be None"):
        penumbra.sweep(GRID, executor="dask")


def test_a_scene_that_cannot_load_fails_its_rows_only():
    rows = penumbra.sweep(dict(scenes=["no-such-scene", "columns"], techniques=["none"], width=32))
    assert "unknown built-in scene 'no-such-scene'" in rows[0]["error"] and rows[1]["error"] is None


def test_references_and_scenes_pickle_to_the_same_bits():
    scene = penumbra.Scene.builtin("columns")
    scene.add_light("point:0,3,0:5")
    again = pickle.loads(pickle.dumps(scene))
    assert again.info() == scene.info()
    r = penumbra._native.sweep_reference(penumbra.Renderer(scene, width=32))
    copy = pickle.loads(pickle.dumps(r))
    assert pickle.dumps(copy) == pickle.dumps(r)


def test_sweep_on_a_local_ray_cluster_gives_the_same_rows(local_rows):
    import ray  # the [ray] extra; CI installs it, so a missing Ray fails here

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        rows = penumbra.sweep(GRID, executor="ray")
    finally:
        ray.shutdown()
    assert without_times(rows) == without_times(local_rows)


def test_sweep_frame_is_the_rows_as_a_data_frame(local_rows):
    import pandas  # the [pandas] extra; CI installs it

    frame = penumbra.sweep_frame(GRID)
    assert isinstance(frame, pandas.DataFrame) and len(frame) == len(local_rows)
    assert list(frame["visibility_rmse"].isna()) == [r["error"] is not None for r in local_rows]
