//! Writes the seed corpora under `fuzz/corpus/` (committed; run again after a loader learns a
//! new feature): `cargo run --manifest-path fuzz/Cargo.toml --example make_corpus`.
//!
//! - `glb`: the small built-in scenes exported by penumbra's own exporter (textures, cut-outs,
//!   translucent panes, an area light, spot and point lights);
//! - `gltf_json`: the same as JSON with their buffer inlined as a `data:` URI, and a hand-made
//!   file naming the texture `t.png`, with a sampler, KHR_texture_transform and a punctual light;
//! - `obj_mtl`, `ply`: small files in each dialect the loaders read (the test files' shapes);
//! - `image`: PNGs (grey, RGB, RGBA, 16-bit, palette) and baseline and progressive-free JPEGs;
//! - `light_look`: every form of the `--light` and `--look-from` grammars, from their docs;
//! - `params`: each technique of the registry and each ambient-occlusion method with every
//!   parameter at its default, and a few combinations their rules govern;
//! - `setup`: scenes in `penumbra_fuzz::scene_from_bytes`'s language: a box on the ground under
//!   each kind of light and material, a non-manifold fan, a mesh with repeated vertices.

use base64::Engine;
use image::ImageEncoder;
use std::path::Path;

fn write(target: &str, name: &str, bytes: &[u8]) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus").join(target);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}

/// A GLB's JSON chunk, its binary chunk inlined as buffer 0's `data:` URI.
fn glb_to_gltf_json(glb: &[u8]) -> Vec<u8> {
    let chunk = |at: usize| {
        let length = u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
        (&glb[at + 8..at + 8 + length], at + 8 + length)
    };
    let (json, next) = chunk(12);
    let (bin, _) = chunk(next);
    let mut document: serde_json::Value = serde_json::from_slice(json).unwrap();
    let uri = format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(bin));
    document["buffers"][0]["uri"] = uri.into();
    serde_json::to_vec(&document).unwrap()
}

fn png(width: u32, height: u32, color: image::ExtendedColorType, texels: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(texels, width, height, color).unwrap();
    out
}

fn jpeg(width: u32, height: u32, quality: u8, texels: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality).write_image(texels, width, height, image::ExtendedColorType::Rgb8).unwrap();
    out
}

fn main() {
    for name in ["cornell", "sphere-box-200", "sphere-box-point-200", "foliage", "area-light", "spot-room"] {
        let scene = penumbra_scene::builtin::by_name(name).unwrap();
        let glb = penumbra_scene::gltf_export::export_glb(&scene);
        write("glb", &format!("{name}.glb"), &glb);
        write("gltf_json", &format!("{name}.gltf"), &glb_to_gltf_json(&glb));
    }
    write("gltf_json", "textured-quad.gltf", TEXTURED_QUAD.as_bytes());

    write("obj_mtl", "cube.obj", CUBE_OBJ.as_bytes());
    write("obj_mtl", "quad-materials.obj", [QUAD_OBJ.as_bytes(), penumbra_fuzz::MTL_SEPARATOR, QUAD_MTL.as_bytes()].concat().as_slice());
    write("obj_mtl", "negative-indices.obj", NEGATIVE_OBJ.as_bytes());

    write("ply", "tetrahedron-ascii.ply", TETRAHEDRON_PLY.as_bytes());
    write("ply", "quad-normals-ascii.ply", QUAD_NORMALS_PLY.as_bytes());
    for (name, format, to_bytes) in [
        ("little", "binary_little_endian", f32::to_le_bytes as fn(f32) -> [u8; 4]),
        ("big", "binary_big_endian", f32::to_be_bytes as fn(f32) -> [u8; 4]),
    ] {
        let mut file = format!("ply\nformat {format} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n").into_bytes();
        for v in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in v {
                file.extend(to_bytes(c));
            }
        }
        file.push(3);
        for i in [0i32, 1, 2] {
            file.extend(if name == "little" { i.to_le_bytes() } else { i.to_be_bytes() });
        }
        write("ply", &format!("triangle-{name}.ply"), &file);
    }

    use image::ExtendedColorType::*;
    write("image", "t.png", include_bytes!("../t.png"));
    write("image", "grey.png", &png(3, 2, L8, &[0, 50, 100, 150, 200, 250]));
    write("image", "grey-alpha.png", &png(2, 1, La8, &[10, 0, 200, 255]));
    write("image", "rgb.png", &png(2, 2, Rgb8, &[255, 0, 0, 0, 255, 0, 0, 0, 255, 9, 9, 9]));
    write("image", "rgba16.png", &png(1, 2, Rgba16, &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]));
    write("image", "rgb-q90.jpg", &jpeg(8, 8, 90, &[200, 100, 50].repeat(64)));
    write("image", "rgb-q20.jpg", &jpeg(16, 3, 20, &(0..16 * 3 * 3).map(|i| (i * 5) as u8).collect::<Vec<_>>()));

    for (i, text) in LIGHT_LOOK.iter().enumerate() {
        write("light_look", &format!("{i}.txt"), text.as_bytes());
    }
    for desc in penumbra::REGISTRY {
        let defaults: String = desc.params.iter().map(|p| format!("{}={}\n", p.key, p.default)).collect();
        write("params", &format!("{}.txt", desc.name), format!("{}\n{defaults}", desc.name).as_bytes());
    }
    for (i, text) in PARAMS.iter().enumerate() {
        write("params", &format!("{i}.txt"), text.as_bytes());
    }
    for method in penumbra::ambient_occlusion::AO_REGISTRY {
        let defaults: String = method.params.iter().map(|p| format!("ao.{}={}\n", p.key, p.default)).collect();
        write("params", &format!("ao-{}.txt", method.name), format!("ao {}\n{defaults}", method.name).as_bytes());
    }

    const GROUND: (&[[i8; 3]], &[[u8; 3]]) = (&[[-12, 0, -12], [12, 0, -12], [12, 0, 12], [-12, 0, 12]], &[[0, 2, 1], [0, 3, 2]]);
    const BOX: (&[[i8; 3]], &[[u8; 3]]) = (
        &[[-2, 1, -2], [2, 1, -2], [2, 5, -2], [-2, 5, -2], [-2, 1, 2], [2, 1, 2], [2, 5, 2], [-2, 5, 2]],
        &[[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]],
    );
    // Three triangles on one edge, and a quad whose vertices repeat.
    const FAN: (&[[i8; 3]], &[[u8; 3]]) = (&[[0, 4, 0], [0, 4, 4], [4, 6, 2], [-4, 6, 2], [0, 8, 2]], &[[0, 1, 2], [0, 1, 3], [1, 0, 4]]);
    const REPEATS: (&[[i8; 3]], &[[u8; 3]]) = (&[[1, 2, 1], [1, 2, 1], [3, 2, 1], [3, 2, 3]], &[[0, 1, 2], [0, 2, 3], [1, 2, 3]]);
    for (name, lights, materials, meshes) in [
        ("point-box", 0b0000_0001, 0b00, &[GROUND, BOX][..]),
        ("sun-spot-cutout", 0b0000_0110, 0b0100, &[GROUND, BOX][..]),
        ("rect-translucent", 0b0000_1000, 0b1000, &[GROUND, BOX][..]),
        ("disk-textured-translucent", 0b0001_0000, 0b1100, &[GROUND, BOX, FAN][..]),
        // Alone: the sphere's tessellated emitter is 2 000 receivers, slow to subdivide.
        ("sphere", 0b0010_0000, 0b00, &[GROUND][..]),
        ("mesh-emitter", 0b0100_0001, 0b0000, &[BOX, GROUND][..]),
        ("non-manifold", 0b1000_0011, 0b0101_0100, &[GROUND, FAN, REPEATS][..]),
    ] {
        let mut bytes = vec![lights, materials];
        for (vertices, triangles) in meshes {
            bytes.extend([vertices.len() as u8, triangles.len() as u8]);
            bytes.extend(vertices.iter().flatten().map(|&c| c as u8));
            bytes.extend(triangles.iter().flatten());
        }
        write("setup", &format!("{name}.bin"), &bytes);
    }
}

const TEXTURED_QUAD: &str = r#"{
  "asset": {"version": "2.0"},
  "extensionsUsed": ["KHR_texture_transform", "KHR_lights_punctual"],
  "extensions": {"KHR_lights_punctual": {"lights": [{"type": "spot", "intensity": 20, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}]}},
  "scene": 0,
  "scenes": [{"nodes": [0, 1]}],
  "nodes": [{"mesh": 0}, {"translation": [0, 2, 0], "rotation": [-0.7071068, 0, 0, 0.7071068], "extensions": {"KHR_lights_punctual": {"light": 0}}}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
  "materials": [{"alphaMode": "MASK", "alphaCutoff": 0.4, "doubleSided": true, "pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.5, 1],
    "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0], "rotation": 0.3, "scale": [2, 2]}}}}}],
  "textures": [{"source": 0, "sampler": 0}],
  "samplers": [{"magFilter": 9728, "minFilter": 9984, "wrapS": 33648, "wrapT": 33071}],
  "images": [{"uri": "t.png"}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
    {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 48},
    {"buffer": 0, "byteOffset": 48, "byteLength": 32},
    {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
  "buffers": [{"byteLength": 92, "uri": "data:application/octet-stream;base64,AACAvwAAAAAAAIC/AACAPwAAAAAAAIC/AACAPwAAAAAAAIA/AACAvwAAAAAAAIA/AAAAAAAAAAAAAIA/AAAAAAAAgD8AAIA/AAAAAAAAgD8AAAEAAgAAAAIAAwA="}]
}
"#;

const CUBE_OBJ: &str = "# a unit cube, shared vertices, quads\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

const QUAD_OBJ: &str = "mtllib m.mtl\no ground\nv -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl leaf\nf 1/1/1 4/4/1 3/3/1 2/2/1\no card\nv -1 1 0\nv 1 1 0\nv 0 2 0\nusemtl glass\nf 5 6 7\n";

const QUAD_MTL: &str = "newmtl leaf\nKd 0.3 0.7 0.2\nmap_Kd t.png\nmap_d t.png\nnewmtl glass\nKd 0.9 0.9 1\nd 0.4\nTr 0.6\nKe 0 0 0\n";

const NEGATIVE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\ng second\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nf -4//  -3 -2 -1\n";

const TETRAHEDRON_PLY: &str = "ply\nformat ascii 1.0\ncomment a tetrahedron\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

const QUAD_NORMALS_PLY: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar uint vertex_index\nend_header\n-1 0 -1 0 1 0\n1 0 -1 0 1 0\n1 0 1 0 1 0\n-1 0 1 0 1 0\n4 0 3 2 1\n";

/// A light spec, then the eye, the target and the field of view (see `penumbra_fuzz::light_look`).
const LIGHT_LOOK: &[&str] = &[
    "point:0,3,0:40\n0,2,8\n0,0,0\n45\n",
    "sun:0,-1,0:3\n1e3,2,-4\n0,0.5,0\n",
    "spot:0,4,0:0,-1,0:60:10,30\n0,10,0.0001\n0,0,0\n179\n",
    "spot:1,2,3:0.2,-1,0.1:1,0.5,0.25\n-3,1,2\n-3,1,2\n",
    "sun:1,1,1:0.5,0.5,0.5\n0,0,0\n0,-1,0\n0.01\n",
];

/// A technique's name, then one `--set KEY=VALUE` a line (see `penumbra_fuzz::params`):
/// combinations beside the defaults.
const PARAMS: &[&str] = &[
    "shadow_map\nfilter=pcss\n",
    "shadow_map\nfilter=vsm\n",
    "reference\npoints=traced\nlight_samples=16\n",
    "ray_traced\ndenoise=bilateral\n",
    "shadow_volume\nmode=zfail\n",
    "radiosity\nmax_elements=1000\n",
    "light_map\ntexels_per_metre=16\n",
    "multi_point\nsamples=16\npattern=halton\n",
    "no_such_technique\nx=1\n",
];
