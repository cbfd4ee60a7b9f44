"""Mitsuba 3 (llvm_ad_rgb, the `direct` integrator) rendering a scene penumbra exported as .glb.

The scene comes from `penumbra scene export NAME --out F.glb`. It is parsed here (json, struct,
numpy: no glTF library) into Mitsuba meshes with world-space positions and vertex normals, one
Lambertian `diffuse` BSDF per material (base colour, `twosided` when the material is double-sided),
penumbra's analytic rect lights (the node extras `penumbra_area_light`) as a `rectangle` with a
one-sided `area` emitter of the material's radiance facing u_half x v_half, and the glTF camera as
a `perspective` sensor (same eye, direction, up, vertical fov, near/far; aspect from the film).
Pixels are box-filtered (`box` rfilter, radius 0.5: the pixel's square), as penumbra's
`points=traced`. The scene's own ambient must be 0.

With `--constant A` the scene is lit by a `constant` emitter of radiance A and nothing else (a
scene with lights is refused: strip them first with strip_lights.py). A Lambertian point then
reflects rho * A * (the cosine-weighted fraction of the sky it sees), which is what penumbra's
`--ambient A --ao reference` computes. The emitter is hidden from camera rays
(`hide_emitters`), so that the background is black as in penumbra, and the film is RGBA: its
alpha is the fraction of the pixel's camera samples that hit a surface.

  python render.py GLB --out F.exr --size N --spp N [--seed S] [--emitter-samples K]
                   [--bsdf-samples K] [--sampler NAME] [--repeat R] [--constant A]

Prints one JSON line: the settings, the thread count and each repeat's render time in ms. The
first render (same spp, same seed) is a warm-up that traces and JIT-compiles the kernels; the
timed renders after it reuse them (the JSON reports their compile time, ~0), so the times are
the rendering alone, not the scene load or the compilation.
"""

import argparse
import json
import math
import os
import struct
import sys
import time

import numpy as np

# Debian's libLLVM, newest first. Dr.Jit 1.5's kernels for bsdf_samples > 0 use fmaximum,
# which LLVM 15's x86 backend cannot select ("LLVM ERROR: Cannot select"): use 16 or later.
LLVM_CANDIDATES = [
    "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1",
    "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
    "/usr/lib/x86_64-linux-gnu/libLLVM-16.so.1",
]
if "DRJIT_LIBLLVM_PATH" not in os.environ:
    found = [p for p in LLVM_CANDIDATES if os.path.exists(p)]
    if not found:
        sys.exit("no libLLVM 16 or later: apt-get install -y libllvm19, or set DRJIT_LIBLLVM_PATH")
    os.environ["DRJIT_LIBLLVM_PATH"] = found[0]

import drjit as dr  # noqa: E402
import mitsuba as mi  # noqa: E402

mi.set_variant("llvm_ad_rgb")

COMPONENTS = {5126: ("<f4", 4), 5125: ("<u4", 4), 5123: ("<u2", 2), 5121: ("u1", 1)}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def read_glb(path):
    data = open(path, "rb").read()
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2:
        sys.exit(f"{path}: not a glTF 2 binary")
    offset, doc, binary = 12, None, b""
    while offset < len(data):
        length, kind = struct.unpack_from("<I4s", data, offset)
        chunk = data[offset + 8 : offset + 8 + length]
        if kind == b"JSON":
            doc = json.loads(chunk)
        elif kind == b"BIN\x00":
            binary = chunk
        offset += 8 + length
    return doc, binary


def accessor(doc, binary, index):
    a = doc["accessors"][index]
    view = doc["bufferViews"][a["bufferView"]]
    dtype, size = COMPONENTS[a["componentType"]]
    width = WIDTH[a["type"]]
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    stride = view.get("byteStride", size * width)
    if stride != size * width:
        sys.exit("interleaved glTF buffers are not supported")
    values = np.frombuffer(binary, dtype=dtype, count=a["count"] * width, offset=start)
    return values.reshape(a["count"], width) if width > 1 else values


def rotate(q, v):
    """Rotates v by the unit quaternion q = (x, y, z, w)."""
    u, w = np.array(q[:3]), q[3]
    return 2 * np.dot(u, v) * u + (w * w - np.dot(u, u)) * np.asarray(v) + 2 * w * np.cross(u, v)


def camera_of(doc):
    for node in doc["nodes"]:
        if "camera" in node:
            camera = doc["cameras"][node["camera"]]
            if camera["type"] != "perspective":
                sys.exit("only perspective cameras")
            q = node.get("rotation", [0, 0, 0, 1])
            eye = np.array(node.get("translation", [0, 0, 0]), dtype=float)
            p = camera["perspective"]
            return {
                "eye": eye,
                "forward": rotate(q, [0, 0, -1]),
                "up": rotate(q, [0, 1, 0]),
                "right": rotate(q, [1, 0, 0]),
                "yfov": p["yfov"],
                "znear": p["znear"],
                "zfar": p.get("zfar", 1e4),
            }
    sys.exit("the scene has no camera")


def material_bsdf(material):
    rgb = material["pbrMetallicRoughness"]["baseColorFactor"][:3]
    bsdf = {"type": "diffuse", "reflectance": {"type": "rgb", "value": rgb}}
    return {"type": "twosided", "bsdf": bsdf} if material.get("doubleSided") else bsdf


def emission(material):
    factor = np.array(material.get("emissiveFactor", [0, 0, 0]), dtype=float)
    strength = material.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
    return factor * strength


def scene_dict(glb_path, size, spp, args):
    doc, binary = read_glb(glb_path)
    ambient = doc["scenes"][0].get("extras", {}).get("penumbra_scene", {}).get("ambient", [0, 0, 0])
    if any(ambient):
        sys.exit("the scene has ambient light; the direct integrator has none")
    if doc.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights"):
        sys.exit("punctual lights are not converted (this benchmark is about area lights)")
    scene = {"type": "scene"}
    for n, node in enumerate(doc["nodes"]):
        if "mesh" not in node:
            continue
        if any(k in node for k in ("matrix", "translation", "rotation", "scale")):
            sys.exit("penumbra exports world-space meshes with identity nodes")
        primitive = doc["meshes"][node["mesh"]]["primitives"][0]
        material = doc["materials"][primitive["material"]]
        area = node.get("extras", {}).get("penumbra_area_light")
        radiance = emission(material)
        if area is not None:
            if area["shape"] != "rect":
                sys.exit(f"area light shape {area['shape']}: only rect is converted")
            if args.constant is not None:
                sys.exit(f"{node.get('name')}: --constant wants a scene without lights (strip_lights.py)")
            if material.get("doubleSided"):
                sys.exit("two-sided area lights are not converted")
            u, v, c = (np.array(area[k], dtype=float) for k in ("u_half", "v_half", "center"))
            normal = np.cross(u, v)
            normal /= np.linalg.norm(normal)
            # Mitsuba's rectangle is [-1, 1]² in z = 0 facing +z: columns u, v, n, centre.
            to_world = np.identity(4)
            to_world[:3, 0], to_world[:3, 1], to_world[:3, 2], to_world[:3, 3] = u, v, normal, c
            scene[f"light{n}"] = {
                "type": "rectangle",
                "to_world": mi.ScalarTransform4f(to_world.tolist()),
                "emitter": {"type": "area", "radiance": {"type": "rgb", "value": radiance.tolist()}},
            }
            continue
        if radiance.any():
            sys.exit(f"mesh {node.get('name')}: emissive meshes other than rect lights are not converted")
        positions = accessor(doc, binary, primitive["attributes"]["POSITION"]).astype(np.float32)
        normals = accessor(doc, binary, primitive["attributes"]["NORMAL"]).astype(np.float32)
        faces = accessor(doc, binary, primitive["indices"]).astype(np.uint32)
        props = mi.Properties()
        props["bsdf"] = mi.load_dict(material_bsdf(material))
        mesh = mi.Mesh(node.get("name", f"mesh{n}"), len(positions), len(faces) // 3, props, has_vertex_normals=True)
        params = mi.traverse(mesh)
        params["vertex_positions"] = dr.ravel(mi.Point3f(positions.T))
        params["vertex_normals"] = dr.ravel(mi.Normal3f(normals.T))
        params["faces"] = mi.UInt32(faces)
        params.update()
        scene[f"mesh{n}"] = mesh
    cam = camera_of(doc)
    scene["sensor"] = {
        "type": "perspective",
        "fov_axis": "y",
        "fov": math.degrees(cam["yfov"]),
        "near_clip": cam["znear"],
        "far_clip": cam["zfar"],
        "to_world": mi.ScalarTransform4f().look_at(
            origin=cam["eye"].tolist(), target=(cam["eye"] + cam["forward"]).tolist(), up=cam["up"].tolist()
        ),
        "film": {
            "type": "hdrfilm",
            "width": size,
            "height": size,
            "rfilter": {"type": "box"},
            "pixel_format": "rgb" if args.constant is None else "rgba",
        },
        "sampler": {"type": args.sampler, "sample_count": spp},
    }
    scene["integrator"] = {"type": "direct", "emitter_samples": args.emitter_samples, "bsdf_samples": args.bsdf_samples}
    if args.constant is not None:
        scene["sky"] = {"type": "constant", "radiance": {"type": "rgb", "value": [args.constant] * 3}}
        scene["integrator"]["hide_emitters"] = True
    return scene


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("glb")
    parser.add_argument("--out", required=True)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--emitter-samples", type=int, default=1)
    parser.add_argument("--bsdf-samples", type=int, default=0)
    parser.add_argument("--sampler", default="stratified")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--warmup-spp", type=int, help="the warm-up render's spp (default --spp's)")
    parser.add_argument("--constant", type=float, help="light the scene by a constant sky of this radiance alone")
    args = parser.parse_args()
    scene = mi.load_dict(scene_dict(args.glb, args.size, args.spp, args))
    image = mi.render(scene, spp=args.warmup_spp or args.spp, seed=args.seed)
    dr.eval(image)
    dr.sync_thread()
    times, compile_ms = [], 0.0
    for _ in range(max(args.repeat, 1)):
        dr.kernel_history_clear() if hasattr(dr, "kernel_history_clear") else None
        dr.set_flag(dr.JitFlag.KernelHistory, True)
        start = time.perf_counter()
        image = mi.render(scene, spp=args.spp, seed=args.seed)
        dr.eval(image)
        dr.sync_thread()
        times.append((time.perf_counter() - start) * 1e3)
        history = dr.kernel_history()
        compile_ms += sum(k.get("codegen_time", 0) + k.get("backend_time", 0) for k in history)
    mi.Bitmap(image).write(args.out)
    print(json.dumps({
        "spp": args.spp,
        "emitter_samples": args.emitter_samples,
        "bsdf_samples": args.bsdf_samples,
        "sampler": args.sampler,
        "seed": args.seed,
        "constant": args.constant,
        "threads": dr.thread_count(),
        "render_ms": [round(t, 3) for t in times],
        "compile_ms_in_timed": round(compile_ms, 3),
    }))


if __name__ == "__main__":
    main()
