"""Frames from Python are the CLI's frames, bit for bit; the Renderer keeps what it built."""

import numpy as np
import pytest

import penumbra

# Three kinds of technique: a GPU map, GPU stencil volumes, and the CPU reference tracer.
CASES = [
    ("columns", "shadow_map", {"filter": "pcf", "taps": 9}),
    ("spot-room", "shadow_volume", {}),
    ("plane-sphere", "reference", {"light_samples": 4}),
]


def cli_frame(cli, tmp_path, scene, technique, params, width, extra=()):
    out = {kind: tmp_path / f"{kind}.exr" for kind in ("radiance", "visibility", "depth", "normal")}
    args = ["render", "--scene", scene, "--technique", technique, "--width", width, "--out", out["radiance"]]
    for key, value in params.items():
        args += ["--set", f"{key}={value}"]
    for kind in ("visibility", "depth", "normal"):
        args += ["--aov", f"{kind}={out[kind]}"]
    cli(*args, *extra)
    return {kind: penumbra.read_exr(path) for kind, path in out.items()}


def stack(channels, names):
    return np.stack([channels[n] for n in names], axis=-1)


@pytest.mark.parametrize("scene,technique,params", CASES)
def test_arrays_are_the_cli_exrs_bit_for_bit(cli, tmp_path, scene, technique, params):
    frame = penumbra.Renderer(penumbra.Scene.builtin(scene), width=96).render(technique=technique, params=params, seed=3)
    exrs = cli_frame(cli, tmp_path, scene, technique, params, 96, extra=["--seed", 3])
    lights = frame.visibility.shape[2]
    assert frame.radiance.shape == (frame.height, 96, 3) and frame.radiance.dtype == np.float32
    np.testing.assert_array_equal(frame.radiance, stack(exrs["radiance"], "RGB"))
    np.testing.assert_array_equal(frame.visibility, stack(exrs["visibility"], [f"light{l}" for l in range(lights)]))
    np.testing.assert_array_equal(frame.depth, exrs["depth"]["Z"])
    np.testing.assert_array_equal(frame.normal, stack(exrs["normal"], "RGB"))


def test_a_moved_camera_is_the_cli_look_and_look_without_arguments_goes_back(cli, tmp_path):
    r = penumbra.Renderer(penumbra.Scene.builtin("columns"), width=80)
    before = r.render("shadow_map").radiance
    r.look(from_=(4.0, 3.0, 6.0), at=(0.0, 0.5, 0.0), fov=40.0)
    moved = r.render("shadow_map").radiance
    exrs = cli_frame(cli, tmp_path, "columns", "shadow_map", {}, 80, extra=["--look-from", "4,3,6", "--look-at", "0,0.5,0", "--fov", "40"])
    np.testing.assert_array_equal(moved, stack(exrs["radiance"], "RGB"))
    assert not np.array_equal(before, moved)
    r.look()
    np.testing.assert_array_equal(r.render("shadow_map").radiance, before)


def test_added_lights_and_ambient_are_the_cli_flags(cli, tmp_path):
    scene = penumbra.Scene.builtin("plane-sphere")
    scene.add_light("point:1,3,1:20")
    frame = penumbra.Renderer(scene, width=64, ambient=0.05).render("shadow_map")
    exrs = cli_frame(cli, tmp_path, "plane-sphere", "shadow_map", {}, 64, extra=["--light", "point:1,3,1:20", "--ambient", "0.05"])
    assert frame.visibility.shape[2] == len(scene.info()["lights"])
    np.testing.assert_array_equal(frame.radiance, stack(exrs["radiance"], "RGB"))


def test_repeated_renders_reuse_the_built_technique_and_give_the_same_bits():
    r = penumbra.Renderer(penumbra.Scene.builtin("columns"), width=64)
    first = r.render("shadow_map", {"filter": "pcss"})
    other = r.render("shadow_volume")
    again = r.render("shadow_map", {"filter": "pcss"})
    np.testing.assert_array_equal(first.visibility, again.visibility)
    assert not np.array_equal(first.visibility, other.visibility)
    assert first.params["filter"] == "pcss"


def test_a_frame_has_timings_a_png_and_debug_aovs_while_it_is_the_last():
    r = penumbra.Renderer(penumbra.Scene.builtin("columns"), width=64)
    frame = r.render("shadow_map")
    assert "gbuffer" in frame.timings and all(ms >= 0 for ms in frame.timings.values())
    png = frame.png()
    assert png.startswith(b"\x89PNG") and frame._repr_png_() == png
    density = frame.aov("texel_density")
    assert density.shape[:2] == (frame.height, frame.width) and np.isfinite(density).any()
    assert frame.aov("depth") is frame.depth
    with pytest.raises(ValueError, match="unknown AOV kind 'nope'; known kinds for shadow_map: visibility"):
        frame.aov("nope")
    r.render("none")
    with pytest.raises(ValueError, match="no longer its renderer's last"):
        frame.aov("shadow_map")


def test_techniques_are_the_cli_table(cli):
    import json

    rows = penumbra.techniques()
    assert rows == json.loads(cli("techniques", "--json").stdout)
    assert "reference" in [row["name"] for row in rows]


def test_scene_info_and_export(cli, tmp_path):
    scene = penumbra.Scene.builtin("foliage")
    info = scene.info()
    assert info == __import__("json").loads(cli("scene", "info", "foliage", "--json").stdout)
    scene.add_light("sun:0,-1,0:2")
    assert len(scene.info()["lights"]) == len(info["lights"]) + 1
    scene.export(tmp_path / "foliage.glb")
    again = penumbra.Scene.load(tmp_path / "foliage.glb")
    assert again.info()["triangles"] == info["triangles"] and len(again.info()["lights"]) == len(info["lights"]) + 1
