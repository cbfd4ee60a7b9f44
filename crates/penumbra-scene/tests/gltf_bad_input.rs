//! Malformed glTF and invalid scenes are clear errors, never panics.

mod common;

use common::{Buffer, invalid_message, parse_message, triangle_document, write_gltf};
use penumbra_scene::gltf_export::export_glb;
use penumbra_scene::{SceneError, builtin};
use serde_json::{Value, json};

/// Writes the triangle fixture after `edit` and loads it (with validation).
fn load_edited(
    test: &str,
    edit: impl FnOnce(&mut Value, &mut Vec<u8>),
) -> penumbra_scene::Result<penumbra_scene::Scene> {
    let dir = common::temp_dir(test);
    let mut buffer = Buffer::default();
    let mut doc = triangle_document(&mut buffer, "t.bin", json!([]));
    let mut bytes = buffer.bytes.clone();
    edit(&mut doc, &mut bytes);
    penumbra_scene::load(&write_gltf(&dir, "t.gltf", &doc, "t.bin", &bytes))
}

fn write_bytes(test: &str, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = common::temp_dir(test).join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn set_f32(bytes: &mut [u8], index: usize, value: f32) {
    bytes[4 * index..4 * index + 4].copy_from_slice(&value.to_le_bytes());
}

#[test]
fn missing_file_is_a_read_error_naming_the_os_error_once() {
    let path = common::temp_dir("missing").join("nothing.glb");
    let e = penumbra_scene::load(&path).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }), "{e}");
    // The message holds the OS error; it is not also the error's source (printed twice).
    assert!(std::error::Error::source(&e).is_none() && e.to_string().contains("No such file"), "{e}");
}

#[test]
fn truncated_and_malformed_glb_containers() {
    let glb = export_glb(&builtin::by_name("plane-sphere").unwrap());
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("half", glb[..glb.len() / 2].to_vec(), "truncated GLB"),
        ("header only", glb[..7].to_vec(), "truncated GLB"),
        // A declared length below the header size (the gltf crate's reader underflows on it).
        ("short length", [b"glTF".as_slice(), &2u32.to_le_bytes(), &4u32.to_le_bytes()].concat(), "truncated GLB"),
        ("version 1", [b"glTF".as_slice(), &1u32.to_le_bytes(), &glb[8..]].concat(), "version 1"),
        ("chunk too long", [&glb[..12], &u32::MAX.to_le_bytes(), &glb[16..]].concat(), "chunk declares"),
    ];
    for (what, bytes, expected) in cases {
        let message = parse_message(penumbra_scene::load(&write_bytes("glb", "bad.glb", &bytes)));
        assert!(message.contains(expected), "{what}: {message}");
    }
}

#[test]
fn invalid_json_and_invalid_documents() {
    let message = parse_message(penumbra_scene::load(&write_bytes("json", "bad.gltf", b"{ \"asset\": ")));
    assert!(message.contains("invalid glTF JSON"), "{message}");
    let message = parse_message(load_edited("bad_index", |doc, _| doc["nodes"][0]["mesh"] = json!(7)));
    assert!(message.contains("invalid glTF document") && message.contains("nodes[0].mesh"), "{message}");
}

#[test]
fn missing_external_buffer_names_its_uri() {
    let dir = common::temp_dir("missing_bin");
    let mut buffer = Buffer::default();
    let doc = triangle_document(&mut buffer, "absent.bin", json!([]));
    let path = dir.join("t.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let message = parse_message(penumbra_scene::load(&path));
    assert!(message.contains("buffer 0 refers to 'absent.bin'"), "{message}");
}

#[test]
fn out_of_range_accessors_and_views_are_errors() {
    let count_too_big =
        parse_message(load_edited("accessor_count", |doc, _| doc["accessors"][0]["count"] = json!(1000)));
    assert!(
        count_too_big.contains("accessor 0") && count_too_big.contains("reads past the end of buffer view 0"),
        "{count_too_big}"
    );
    let offset_too_big =
        parse_message(load_edited("accessor_offset", |doc, _| doc["accessors"][2]["byteOffset"] = json!(8)));
    assert!(offset_too_big.contains("accessor 2"), "{offset_too_big}");
    let view_too_long =
        parse_message(load_edited("view_length", |doc, _| doc["bufferViews"][1]["byteLength"] = json!(4096)));
    assert!(
        view_too_long.contains("buffer view 1") && view_too_long.contains("past the end of buffer 0"),
        "{view_too_long}"
    );
    let short_buffer = parse_message(load_edited("short_buffer", |_, bytes| bytes.truncate(20)));
    assert!(short_buffer.contains("byteLength"), "{short_buffer}");
    let stride = parse_message(load_edited("stride", |doc, _| doc["bufferViews"][0]["byteStride"] = json!(4)));
    assert!(stride.contains("stride"), "{stride}");
    let sparse = parse_message(load_edited("sparse", |doc, _| {
        doc["accessors"][0]["sparse"] = json!({
            "count": 1,
            "indices": { "bufferView": 2, "componentType": 5125 },
            "values": { "bufferView": 0 },
        })
    }));
    assert!(sparse.contains("sparse"), "{sparse}");
    let mismatch = parse_message(load_edited("normal_count", |doc, _| doc["accessors"][1]["count"] = json!(2)));
    assert!(mismatch.contains("NORMAL"), "{mismatch}");
}

#[test]
fn index_out_of_range_is_an_error() {
    let message =
        parse_message(load_edited("index_range", |_, bytes| bytes[72..76].copy_from_slice(&5u32.to_le_bytes())));
    assert!(message.contains("index 5 is out of range") && message.contains("mesh 'tri'"), "{message}");
}

#[test]
fn node_cycles_and_unsupported_required_extensions_are_errors() {
    let cycle = parse_message(load_edited("cycle", |doc, _| doc["nodes"][0]["children"] = json!([0])));
    assert!(cycle.contains("node 0 ('tri') is reached twice"), "{cycle}");
    let draco = parse_message(load_edited("draco", |doc, _| {
        doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
        doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    }));
    assert!(draco.contains("KHR_draco_mesh_compression"), "{draco}");
}

#[test]
fn dangling_light_and_camera_references_are_errors() {
    let light = parse_message(load_edited("dangling_light", |doc, _| {
        doc["nodes"][0]["extensions"] = json!({ "KHR_lights_punctual": { "light": 0 } });
    }));
    assert!(light.contains("invalid glTF document"), "{light}");
    let camera = parse_message(load_edited("camera_type", |doc, _| {
        doc["cameras"] =
            json!([{ "type": "perspective", "orthographic": { "xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 9.0 } }]);
        doc["nodes"][0]["camera"] = json!(0);
    }));
    assert!(camera.contains("camera 0 lacks the projection object"), "{camera}");
}

#[test]
fn nan_vertex_is_named_by_its_accessor_element_and_value() {
    let message = parse_message(load_edited("nan", |_, bytes| set_f32(bytes, 4, f32::NAN)));
    assert!(message.contains("mesh 'tri'") && message.contains("POSITION element 1 is (1, NaN, 0)"), "{message}");
}

#[test]
fn a_binary_file_that_is_not_glb_is_not_called_json() {
    let message = parse_message(penumbra_scene::load(&write_bytes("not_glb", "x.glb", b"\x00\x01 not a glb file")));
    assert!(message.contains("not a binary glTF (GLB) file") && !message.contains("JSON"), "{message}");
}

/// The triangle fixture with its buffer at `uri` (relative to the .gltf's folder `scene/`),
/// the buffer file written at `file` (relative to the test folder).
fn load_with_buffer_at(test: &str, uri: &str, file: &str, options: &penumbra_scene::LoadOptions) -> penumbra_scene::Result<penumbra_scene::Scene> {
    let dir = common::temp_dir(test);
    let mut buffer = Buffer::default();
    let doc = triangle_document(&mut buffer, uri, json!([]));
    let scene_dir = dir.join("scene");
    std::fs::create_dir_all(&scene_dir).unwrap();
    let bin = dir.join(file);
    std::fs::create_dir_all(bin.parent().unwrap()).unwrap();
    std::fs::write(&bin, &buffer.bytes).unwrap();
    let path = scene_dir.join("t.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    penumbra_scene::load_with(&path, options)
}

#[test]
fn buffers_outside_the_scene_folder_are_refused_unless_allowed() {
    let strict = penumbra_scene::LoadOptions::default();
    let allowed = penumbra_scene::LoadOptions { allow_outside_paths: true };
    load_with_buffer_at("inside", "data/t.bin", "scene/data/t.bin", &strict).unwrap();
    let message = parse_message(load_with_buffer_at("climbs", "../t.bin", "t.bin", &strict));
    assert!(message.contains("buffer 0 URI '../t.bin' climbs out") && message.contains("--allow-outside-paths"), "{message}");
    load_with_buffer_at("climbs_allowed", "../t.bin", "t.bin", &allowed).unwrap();
    let absolute = common::temp_dir("absolute_target").join("t.bin");
    let uri = format!("file://{}", absolute.display());
    let message = parse_message(load_with_buffer_at("absolute", &uri, "scene/unused.bin", &strict));
    assert!(message.contains("is an absolute path"), "{message}");
    // /etc/hostname through ../: refused before anything is read.
    let message = parse_message(load_with_buffer_at("etc", "../../../../../../../../etc/hostname", "scene/unused.bin", &strict));
    assert!(message.contains("climbs out"), "{message}");
}

#[test]
fn images_outside_the_scene_folder_are_refused_too() {
    let message = parse_message(load_edited("image", |doc, _| doc["images"] = json!([{ "uri": "../../secret.png" }])));
    assert!(message.contains("image 0 URI '../../secret.png' climbs out"), "{message}");
}

/// The textured triangle fixture (one material, texture 0 of image 0) after `edit`.
fn load_textured_edited(test: &str, image: Value, edit: impl FnOnce(&mut Value)) -> penumbra_scene::Result<penumbra_scene::Scene> {
    let dir = common::temp_dir(test);
    let mut buffer = Buffer::default();
    let mut doc = common::textured_document(&mut buffer, "t.bin", json!({
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
        "textures": [{ "source": 0, "sampler": 0 }],
        "samplers": [{}],
        "images": [image],
    }));
    edit(&mut doc);
    penumbra_scene::load(&write_gltf(&dir, "t.gltf", &doc, "t.bin", &buffer.bytes))
}

#[test]
fn malformed_image_objects_are_errors_before_the_gltf_crate_sees_them() {
    let cases = [
        (json!({}), "image 0 has neither a uri nor a bufferView"),
        (json!({ "name": "both", "uri": "a.png", "bufferView": 0, "mimeType": "image/png" }), "image 0 has both a uri and a bufferView"),
        (json!({ "bufferView": 0 }), "image 0 is stored in a bufferView but has no mimeType"),
        (json!({ "bufferView": 99, "mimeType": "image/png" }), "images[0].bufferView"),
        (json!({ "uri": "data:image/png;base64,@@@@" }), "image 0: bad base64 data URI"),
        (json!({ "uri": "data:image/png,rawbytes" }), "image 0: only base64 data URIs"),
        (json!({ "uri": "absent.png" }), "image 0 ('absent.png') refers to 'absent.png'"),
    ];
    for (image, expected) in cases {
        // Neither, both and a missing mimeType are errors whether or not a material uses the image.
        let message = parse_message(load_textured_edited("bad_image", image.clone(), |_| {}));
        assert!(message.contains(expected), "{image}: {message}");
    }
    let message = parse_message(load_edited("unused_bad_image", |doc, _| doc["images"] = json!([{ "mimeType": "image/png" }])));
    assert!(message.contains("image 0 has neither"), "{message}");
    // A view that reaches past its buffer.
    let message = parse_message(load_textured_edited("image_view_range", json!({ "bufferView": 0, "mimeType": "image/png" }), |doc| {
        doc["bufferViews"][0]["byteOffset"] = json!(100);
    }));
    assert!(message.contains("image 0: buffer view 0 (offset 100, 36 bytes) reaches past the end of buffer 0 (132 bytes)"), "{message}");
}

#[test]
fn bad_texture_sampler_and_alpha_fields_are_errors_naming_the_field() {
    type Edit = fn(&mut Value);
    let cases: [(&str, Edit, &str); 7] = [
        ("source", |doc| doc["textures"][0]["source"] = json!(5), "textures[0].source"),
        ("sampler", |doc| doc["textures"][0]["sampler"] = json!(3), "textures[0].sampler"),
        ("index", |doc| doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = json!(2), "baseColorTexture.index"),
        ("mag", |doc| doc["samplers"][0]["magFilter"] = json!(1234), "samplers[0].magFilter"),
        ("min", |doc| doc["samplers"][0]["minFilter"] = json!(1), "samplers[0].minFilter"),
        ("wrap", |doc| doc["samplers"][0]["wrapS"] = json!(7), "samplers[0].wrapS"),
        ("mode", |doc| doc["materials"][0]["alphaMode"] = json!("GLOSSY"), "materials[0].alphaMode"),
    ];
    let png = common::png(1, 1, image::ExtendedColorType::Rgba8, &[1, 2, 3, 4]);
    let image = json!({ "uri": format!("data:image/png;base64,{}", common::base64(&png)) });
    for (what, edit, expected) in cases {
        let message = parse_message(load_textured_edited(&format!("bad_field_{what}"), image.clone(), edit));
        assert!(message.contains(expected), "{what}: {message}");
    }
}

#[test]
fn required_image_format_extensions_are_errors() {
    for extension in ["KHR_texture_basisu", "EXT_texture_webp"] {
        let message = parse_message(load_edited(extension, |doc, _| {
            doc["extensionsUsed"] = json!([extension]);
            doc["extensionsRequired"] = json!([extension]);
        }));
        assert!(message.contains(&format!("requires the glTF extension {extension}")), "{message}");
    }
}

#[test]
fn declared_sizes_are_checked_against_the_file_before_anything_is_allocated() {
    let before = common::peak_memory();
    // A 4 GB buffer declared in a file of a few hundred bytes.
    let message = parse_message(load_edited("huge_buffer", |doc, _| doc["buffers"][0]["byteLength"] = json!(4u64 << 30)));
    assert!(message.contains("declares a byteLength of 4294967296"), "{message}");
    // 2^31 elements of zeros: an accessor without a buffer view (which would read as zeros)
    // is refused by the document's validation.
    let message = parse_message(load_edited("huge_accessor", |doc, _| {
        doc["accessors"][0]["count"] = json!(1u64 << 31);
        doc["accessors"][0].as_object_mut().unwrap().remove("bufferView");
    }));
    assert!(message.contains("accessors[0].bufferView"), "{message}");
    // 2^31 elements through a view of 36 bytes.
    let message = parse_message(load_edited("huge_count", |doc, _| doc["accessors"][0]["count"] = json!(1u64 << 31)));
    assert!(message.contains("reads past the end of buffer view"), "{message}");
    if let (Some(before), Some(after)) = (before, common::peak_memory()) {
        assert!(after < before + (256 << 20), "peak memory grew from {before} to {after} bytes");
    }
}

#[test]
fn a_data_uri_is_decoded_up_to_its_byte_length() {
    let dir = common::temp_dir("data_uri");
    let mut buffer = Buffer::default();
    let mut doc = triangle_document(&mut buffer, "unused.bin", json!([]));
    // The buffer's data twice over: only the declared byteLength is decoded and kept.
    let doubled = [buffer.bytes.clone(), buffer.bytes.clone()].concat();
    doc["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{}", base64_encode(&doubled)));
    let path = dir.join("t.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let scene = penumbra_scene::load(&path).unwrap();
    assert_eq!(scene.meshes[0].triangles.len(), 1);
    // Shorter than declared is an error.
    doc["buffers"][0]["byteLength"] = json!(doubled.len() + 12);
    std::fs::write(&path, doc.to_string()).unwrap();
    let message = parse_message(penumbra_scene::load(&path));
    assert!(message.contains("declares a byteLength"), "{message}");
}

fn base64_encode(bytes: &[u8]) -> String {
    const TABLE: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let n = (chunk[0] as u32) << 16 | (*chunk.get(1).unwrap_or(&0) as u32) << 8 | *chunk.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            out.push(if i <= chunk.len() { TABLE[(n >> (18 - 6 * i) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

#[test]
fn a_buffer_longer_than_its_byte_length_loads() {
    // glTF requires them to agree; the extra bytes are ignored with a warning.
    let scene = load_edited("long_buffer", |_, bytes| bytes.extend([0u8; 64])).unwrap();
    assert_eq!(scene.meshes.len(), 1);
}

#[test]
fn degenerate_triangles_are_dropped_and_an_empty_mesh_is_invalid() {
    let scene = load_edited("degenerate", |doc, bytes| {
        // Indices 0 1 2 | 0 1 3 | 1 1 2, vertex 3 on the line through 0 and 1.
        let positions = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0];
        let normals = [[0.0f32, 0.0, 1.0]; 4].concat();
        let indices = [0u32, 1, 2, 0, 1, 3, 1, 1, 2];
        *bytes = positions
            .iter()
            .chain(&normals)
            .flat_map(|f| f.to_le_bytes())
            .chain(indices.iter().flat_map(|i| i.to_le_bytes()))
            .collect();
        doc["buffers"][0]["byteLength"] = json!(bytes.len());
        doc["bufferViews"] = json!([
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 96, "byteLength": 36 },
        ]);
        doc["accessors"][0]["count"] = json!(4);
        doc["accessors"][1]["count"] = json!(4);
        doc["accessors"][2]["count"] = json!(9);
    })
    .unwrap();
    assert_eq!(scene.meshes[0].triangles, vec![[0, 1, 2]]);
    assert_eq!(scene.meshes[0].ws_positions.len(), 3, "the unused vertex is removed");

    let message =
        invalid_message(load_edited("all_degenerate", |_, bytes| bytes[76..80].copy_from_slice(&0u32.to_le_bytes())));
    assert!(message.contains("mesh 0 ('tri') has no (non-degenerate) triangles"), "{message}");
}

#[test]
fn zero_area_and_negative_lights_are_invalid() {
    let zero = invalid_message(load_edited("zero_area_light", |doc, _| {
        doc["nodes"][0]["extras"] = json!({ "penumbra_area_light": {
            "name": "flat", "shape": "rect", "center": [0.0, 1.0, 0.0], "u_half": [0.0, 0.0, 0.0], "v_half": [1.0, 0.0, 0.0],
        } });
    }));
    assert!(zero.contains("light 0 ('flat') has zero area"), "{zero}");
    let negative = invalid_message(load_edited("negative_light", |doc, _| {
        doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        doc["extensions"] =
            json!({ "KHR_lights_punctual": { "lights": [{ "name": "anti", "type": "point", "intensity": -5.0 }] } });
        doc["nodes"][0]["extensions"] = json!({ "KHR_lights_punctual": { "light": 0 } });
    }));
    assert!(negative.contains("light 0 ('anti') has intensity") && negative.contains("non-negative"), "{negative}");
    let bad_extras = parse_message(load_edited("bad_extras", |doc, _| {
        doc["nodes"][0]["extras"] = json!({ "penumbra_area_light": { "shape": "cone" } });
    }));
    assert!(bad_extras.contains("unknown shape"), "{bad_extras}");
}

#[test]
fn unknown_extension_and_builtin_names_are_errors() {
    let path = common::temp_dir("unsupported").join("scene.fbx");
    assert!(matches!(penumbra_scene::load(&path), Err(SceneError::UnsupportedFormat(_))));
    let message = penumbra_scene::load_named_or_path("no-such-scene").unwrap_err().to_string();
    assert!(message.contains("plane-sphere"), "{message}");
}

/// xorshift64 (Marsaglia 03): a fixed, dependency-free sequence for the mutation test.
struct XorShift(u64);

impl XorShift {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

/// Replaces some integers (indices, offsets, counts, enums) with values that break them.
fn mutate(value: &mut Value, rng: &mut XorShift) {
    const NUMBERS: [i64; 8] = [0, -1, 3, 7, 5121, 34962, 1_000_000_000, 4_294_967_295];
    match value {
        Value::Number(n) if n.is_u64() && rng.below(8) == 0 => *value = json!(NUMBERS[rng.below(NUMBERS.len())]),
        Value::Array(items) => items.iter_mut().for_each(|v| mutate(v, rng)),
        Value::Object(fields) => fields.values_mut().for_each(|v| mutate(v, rng)),
        _ => {}
    }
}

#[test]
fn mutated_documents_are_errors_or_scenes_never_panics() {
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let dir = common::temp_dir("mutations");
    // foliage: images in the binary buffer, samplers, textures and alpha modes to break too.
    for (scene, count) in [("spot-room", 300), ("foliage", 150)] {
        let glb = export_glb(&builtin::by_name(scene).unwrap());
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        let original: Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
        let bin = &glb[20 + json_len..];
        for i in 0..count {
            let mut doc = original.clone();
            mutate(&mut doc, &mut rng);
            let mut json = serde_json::to_vec(&doc).unwrap();
            json.resize(json.len().div_ceil(4) * 4, b' ');
            let total = (12 + 8 + json.len() + bin.len()) as u32;
            let bytes = [
                b"glTF".as_slice(),
                &2u32.to_le_bytes(),
                &total.to_le_bytes(),
                &(json.len() as u32).to_le_bytes(),
                b"JSON",
                &json,
                bin,
            ]
            .concat();
            let path = dir.join(format!("{scene}-{i}.glb"));
            std::fs::write(&path, &bytes).unwrap();
            // Any outcome but a panic is fine.
            let _ = penumbra_scene::load(&path);
        }
    }
}
