"""Ambient occlusion from Python: the CLI's --ao frames bit for bit, its AOV, its methods'
table, its errors, and compare's ambient_occlusion section with arrays."""

import numpy as np
import pytest

import penumbra


def test_ao_frames_are_the_cli_render_bit_for_bit(cli, tmp_path):
    out, aov = tmp_path / "r.exr", tmp_path / "ao.exr"
    cli("render", "--scene", "columns", "--width", 64, "--ambient", 0.8, "--ao", "gtao", "--set", "ao.radius=0.5",
        "--set", "ao.resolution=half", "--out", out, "--aov", f"ambient_occlusion={aov}")
    renderer = penumbra.Renderer(penumbra.Scene.builtin("columns"), width=64, ambient=0.8)
    frame = renderer.render(ao="gtao", ao_params={"radius": 0.5, "resolution": "half"})
    exr = penumbra.read_exr(aov)
    np.testing.assert_array_equal(frame.ambient_occlusion, exr["ao"])
    np.testing.assert_array_equal(frame.aov("ambient_occlusion"), exr["ao"])
    np.testing.assert_array_equal(frame.radiance, np.stack([penumbra.read_exr(out)[c] for c in "RGB"], axis=-1))
    assert frame.ambient_occlusion.shape == (frame.height, 64) and frame.ambient_occlusion.min() < 0.9
    assert any(label.startswith("ambient_occlusion/") for label in frame.timings)
    # Without a method the same renderer gives AO = 1 again, and the image without it.
    plain = renderer.render()
    assert (plain.ambient_occlusion == 1.0).all() and (plain.radiance >= frame.radiance).all()


def test_ao_methods_are_the_cli_table_and_errors_are_value_errors(cli):
    import json
    assert penumbra.ao_methods() == json.loads(cli("techniques", "--ao", "--json").stdout)
    renderer = penumbra.Renderer(penumbra.Scene.builtin("plane-sphere"), width=16, ambient=1.0)
    with pytest.raises(ValueError, match="known methods: none, reference"):
        renderer.render(ao="hemisphere")
    with pytest.raises(ValueError, match="ao.radius"):
        renderer.render(ao="gtao", ao_params={"radius": float("nan")})
    with pytest.raises(ValueError, match="ao.samples"):
        renderer.render(ao="reference", ao_params={"samples": 0})


def test_compare_measures_ao_methods_with_arrays(tmp_path):
    report = penumbra.compare("columns", techniques="none", width=40, ambient=1.0, ao=["gtao", "ray_traced samples=4"],
                              ao_params={"radius": 0.5, "reference": {"samples": 16}}, out=tmp_path)
    ao = report["ambient_occlusion"]
    assert [m["label"] for m in ao["methods"]] == ["gtao", "ray_traced samples=4"]
    truth = ao["references"][0]["ao"]
    for m in ao["methods"]:
        np.testing.assert_allclose(m["difference"], m["ao"] - truth)
        rmse = float(np.sqrt(np.mean(m["difference"][~report["reference"]["images"]["background"]] ** 2)))
        assert abs(rmse - m["metrics"]["rmse"]) < 1e-4
    assert (tmp_path / "report.html").read_text().count('class="ao-row"') == 2
