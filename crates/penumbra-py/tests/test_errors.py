"""Every error is the named exception with the CLI's text; Ctrl-C cancels; the GIL is free."""

import json
import os
import signal
import threading
import time

import numpy as np
import pytest

import penumbra


@pytest.fixture(scope="module")
def renderer():
    return penumbra.Renderer(penumbra.Scene.builtin("columns"), width=48)


def cli_error(cli, *args):
    done = cli(*args, check=False)
    assert done.returncode == 1, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


def test_unknown_technique_and_bad_parameters_are_value_errors_with_the_cli_text(cli, renderer):
    cases = [
        ("nope", {}, ["--technique", "nope"]),
        ("shadow_map", {"filter": "blurry"}, ["--technique", "shadow_map", "--set", "filter=blurry"]),
        ("shadow_map", {"no_such_key": 1}, ["--technique", "shadow_map", "--set", "no_such_key=1"]),
        ("shadow_map", {"taps": 10_000}, ["--technique", "shadow_map", "--set", "taps=10000"]),
    ]
    for technique, params, flags in cases:
        with pytest.raises(ValueError) as raised:
            renderer.render(technique, params)
        expected = cli_error(cli, "render", "--scene", "columns", "--width", "48", "--out", "/tmp/penumbra-pytest.png", *flags)
        assert str(raised.value) == expected


def test_parameter_values_must_be_plain_values(renderer):
    with pytest.raises(ValueError, match="parameter 'taps' must be a str, bool, int or float, got list"):
        renderer.render("shadow_map", {"taps": [1, 2]})
    with pytest.raises(ValueError, match="spp must be at least 1"):
        renderer.render("reference", spp=0)


def test_scene_errors_are_value_errors_with_the_cli_text(cli, tmp_path):
    with pytest.raises(ValueError) as raised:
        penumbra.Scene.builtin("no-such-scene")
    assert str(raised.value) == cli_error(cli, "scene", "info", "no-such-scene")
    broken = tmp_path / "broken.gltf"
    broken.write_text("{ not json")
    with pytest.raises(ValueError) as raised:
        penumbra.Scene.load(broken)
    assert str(raised.value) == cli_error(cli, "scene", "info", broken)
    with pytest.raises(ValueError, match=r"^--light lamp:1: "):
        penumbra.Scene.builtin("columns").add_light("lamp:1")
    with pytest.raises(ValueError, match=r"^--camera 5: the scene has 1 camera\(s\)"):
        penumbra.Renderer(penumbra.Scene.builtin("columns"), camera=5)
    with pytest.raises(ValueError, match="terminator must be 'offset' or 'raw'"):
        penumbra.Renderer(penumbra.Scene.builtin("columns"), terminator="smooth")
    with pytest.raises(ValueError, match="image size 100000x"):
        penumbra.Renderer(penumbra.Scene.builtin("columns"), width=100_000)


def test_look_errors_keep_the_camera(renderer):
    before = renderer.render("none").radiance
    with pytest.raises(ValueError, match="^--look-from needs --look-at"):
        renderer.look(from_=(1, 2, 3))
    with pytest.raises(ValueError, match=r"^--fov: '200' is not a number of degrees in \(0, 180\)"):
        renderer.look(from_=(1, 2, 3), at=(0, 0, 0), fov=200)
    with pytest.raises(ValueError, match="from_: expected 3 coordinates"):
        renderer.look(from_=(1, 2), at=(0, 0, 0))
    with pytest.raises(ValueError, match="^--look-from/--look-at/--fov: the eye and the target are the same point"):
        renderer.look(from_=(1, 1, 1), at=(1, 1, 1))
    np.testing.assert_array_equal(renderer.render("none").radiance, before)


def test_a_scene_outside_its_folder_is_refused_unless_allowed(tmp_path):
    inner = tmp_path / "scene"
    inner.mkdir()
    (tmp_path / "triangle.bin").write_bytes(np.array([0, 0, 0, 1, 0, 0, 0, 1, 0], dtype=np.float32).tobytes())
    gltf = {
        "asset": {"version": "2.0"},
        "buffers": [{"uri": "../triangle.bin", "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    }
    path = inner / "outside.gltf"
    path.write_text(json.dumps(gltf))
    with pytest.raises(ValueError, match="outside"):
        penumbra.Scene.load(path)
    assert penumbra.Scene.load(path, allow_outside_paths=True).info()["triangles"] == 1


def test_an_unwritable_export_is_an_os_error(tmp_path):
    with pytest.raises(OSError, match="cannot write"):
        penumbra.Scene.builtin("columns").export(tmp_path / "missing" / "x.glb")
    with pytest.raises(ValueError, match="use a .glb file name"):
        penumbra.Scene.builtin("columns").export(tmp_path / "x.gltf")


def slow_reference():
    """A reference render of several seconds on lavapipe's CPU (and on any GPU: it is CPU work)."""
    return penumbra.Renderer(penumbra.Scene.builtin("area-light"), width=320)


def test_ctrl_c_cancels_the_reference_and_the_renderer_works_after(renderer):
    # Python installs its KeyboardInterrupt handler only where SIGINT is not ignored at start,
    # and a shell ignores it for the jobs it starts in the background (`./scripts/test.sh &`):
    # there the SIGINT below was dropped and the render ran to its end. Install it here.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        r = slow_reference()
        timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
        started = time.monotonic()
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            r.render("reference", {"light_samples": 4096})
        assert time.monotonic() - started < 20
    finally:
        signal.signal(signal.SIGINT, previous)
    # The cancel flag is down again: the next render runs to the end.
    assert renderer.render("reference", {"light_samples": 1}).radiance.shape[2] == 3


def test_the_gil_is_released_while_rendering():
    r = slow_reference()
    # A render of about half a second on this machine, whatever its speed.
    started = time.monotonic()
    r.render("reference", {"light_samples": 16})
    samples = int(min(4096, max(16, 16 * 0.5 / max(time.monotonic() - started, 1e-3))))
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    counter = threading.Thread(target=count)
    counter.start()
    started = time.monotonic()
    r.render("reference", {"light_samples": samples})
    took = time.monotonic() - started
    stop.set()
    counter.join()
    during = [t for t in ticks if started < t < started + took]
    # A thread that ticks every 5 ms kept ticking through the render (at least a quarter of the
    # ticks a free interpreter would give it; holding the GIL, it would get none).
    assert len(during) > took / 0.005 / 4, (took, samples, len(during))
