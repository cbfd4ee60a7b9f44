"""Removes every light from a .glb that `penumbra scene export` wrote, for renders lit by a sky alone.

  python strip_lights.py IN.glb OUT.glb

Under a constant sky of radiance A a Lambertian point reflects rho * A * AO, so an image of a
scene with no other light is the ambient occlusion itself, in both penumbra and Mitsuba. The
export carries three kinds of light, and each goes:

- `KHR_lights_punctual` lights: the root extension's list, the nodes that instance them, and the
  extension's name in `extensionsUsed`/`extensionsRequired`;
- area lights: penumbra's loader makes every emissive primitive a light (analytic when its node
  has `extras.penumbra_area_light`, else a mesh light), so every node whose mesh emits goes;
- nodes left with nothing to draw after that (a light's own node).

Nodes are renumbered in `scenes[].nodes` and `children`; meshes, materials and the binary chunk
stay as they are (an unused mesh is valid glTF and neither renderer reads one no node
instances). The scene's ambient (`extras.penumbra_scene.ambient`) is left alone: the renderers
are given the sky on their command lines. Needs only the standard library.
"""

import json
import struct
import sys

LIGHTS = "KHR_lights_punctual"


def read_glb(path):
    data = open(path, "rb").read()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2 or length != len(data):
        sys.exit(f"{path}: not a glTF 2 binary")
    offset, chunks = 12, []
    while offset < len(data):
        size, kind = struct.unpack_from("<I4s", data, offset)
        chunks.append((kind, data[offset + 8 : offset + 8 + size]))
        offset += 8 + size
    if not chunks or chunks[0][0] != b"JSON":
        sys.exit(f"{path}: the first chunk is not JSON")
    return json.loads(chunks[0][1]), chunks[1:]


def write_glb(path, doc, rest):
    # glTF 2.0 §4.4.3: every chunk starts on a 4-byte boundary, so the JSON chunk is padded with
    # spaces (still valid JSON) and the binary chunk with zeros; the header holds the total.
    text = json.dumps(doc, separators=(",", ":")).encode()
    chunks = [(b"JSON", text + b" " * (-len(text) % 4))]
    chunks += [(kind, body + b"\0" * (-len(body) % 4)) for kind, body in rest]
    body = b"".join(struct.pack("<I4s", len(c), kind) + c for kind, c in chunks)
    with open(path, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)


def emits(doc, mesh_index):
    for primitive in doc["meshes"][mesh_index]["primitives"]:
        material = doc.get("materials", [])[primitive["material"]] if "material" in primitive else {}
        strength = material.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
        if any(c * strength > 0 for c in material.get("emissiveFactor", [0, 0, 0])):
            return True
    return False


def strip(doc):
    """Drops the lights from `doc` in place; returns the names of the nodes it removed."""
    for key in ("skins", "animations"):
        if doc.get(key):
            sys.exit(f"the file has {key}: their node indices are not renumbered here")
    doc.get("extensions", {}).pop(LIGHTS, None)
    if "extensions" in doc and not doc["extensions"]:
        del doc["extensions"]
    for key in ("extensionsUsed", "extensionsRequired"):
        if key in doc:
            doc[key] = [e for e in doc[key] if e != LIGHTS]
            if not doc[key]:
                del doc[key]
    nodes = doc.get("nodes", [])
    keep, removed = [], []
    for node in nodes:
        node.get("extensions", {}).pop(LIGHTS, None)
        if "extensions" in node and not node["extensions"]:
            del node["extensions"]
        light = "mesh" in node and emits(doc, node["mesh"])
        empty = not any(k in node for k in ("mesh", "camera", "children"))
        (removed if light or empty else keep).append(node)
    new_index = {id(node): i for i, node in enumerate(keep)}
    renumber = lambda indices: [new_index[id(nodes[i])] for i in indices if id(nodes[i]) in new_index]
    for node in keep:
        if "children" in node:
            node["children"] = renumber(node["children"])
    for scene in doc.get("scenes", []):
        scene["nodes"] = renumber(scene.get("nodes", []))
    doc["nodes"] = keep
    return [node.get("name", "?") for node in removed]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    doc, rest = read_glb(sys.argv[1])
    removed = strip(doc)
    write_glb(sys.argv[2], doc, rest)
    print(f"{sys.argv[2]}: removed {len(removed)} light node(s): {', '.join(removed) or 'none'}", file=sys.stderr)


if __name__ == "__main__":
    main()
