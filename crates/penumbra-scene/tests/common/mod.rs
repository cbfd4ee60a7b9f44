//! Fixture writers shared by the glTF tests: small documents built in code, written to a
//! per-test folder under Cargo's integration-test temp dir.

// Each test binary compiles this module and uses a different subset of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use penumbra_scene::SceneError;
use serde_json::{Value, json};

/// A fresh, empty folder for one test.
pub fn temp_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("penumbra-scene").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create the test folder");
    dir
}

/// A binary buffer with its views and accessors, one view per accessor.
#[derive(Default)]
pub struct Buffer {
    pub bytes: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

impl Buffer {
    fn push(&mut self, bytes: Vec<u8>, accessor: Value) -> usize {
        self.views.push(json!({ "buffer": 0, "byteOffset": self.bytes.len(), "byteLength": bytes.len() }));
        self.bytes.extend(bytes);
        let mut accessor = accessor;
        accessor["bufferView"] = json!(self.views.len() - 1);
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// An f32 accessor of `type_name` ("VEC3", "VEC2") elements.
    pub fn floats(&mut self, values: &[f32], type_name: &str) -> usize {
        let per = if type_name == "VEC2" { 2 } else { 3 };
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.push(bytes, json!({ "componentType": 5126, "count": values.len() / per, "type": type_name }))
    }

    /// A u32 index accessor.
    pub fn indices(&mut self, values: &[u32]) -> usize {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.push(bytes, json!({ "componentType": 5125, "count": values.len(), "type": "SCALAR" }))
    }

    /// A glTF document: `rest` (nodes, meshes, scenes, ...) plus this buffer under `uri`.
    pub fn document(&self, uri: &str, rest: Value) -> Value {
        let mut doc = json!({
            "asset": { "version": "2.0" },
            "buffers": [{ "uri": uri, "byteLength": self.bytes.len() }],
            "bufferViews": self.views,
            "accessors": self.accessors,
        });
        for (key, value) in rest.as_object().expect("an object").clone() {
            doc[key] = value;
        }
        doc
    }
}

/// One triangle in the z = 0 plane, counter-clockwise seen from +Z, with +Z normals: a mesh
/// accessor set `(positions, normals, indices)` in `buffer`.
pub fn triangle(buffer: &mut Buffer) -> (usize, usize, usize) {
    let positions = buffer.floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], "VEC3");
    let normals = buffer.floats(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0], "VEC3");
    let indices = buffer.indices(&[0, 1, 2]);
    (positions, normals, indices)
}

/// A document with one node holding one triangle mesh with the given material list.
pub fn triangle_document(buffer: &mut Buffer, uri: &str, materials: Value) -> Value {
    let (positions, normals, indices) = triangle(buffer);
    let primitive = if materials.as_array().is_some_and(|m| !m.is_empty()) {
        json!({ "attributes": { "POSITION": positions, "NORMAL": normals }, "indices": indices, "material": 0 })
    } else {
        json!({ "attributes": { "POSITION": positions, "NORMAL": normals }, "indices": indices })
    };
    let mut rest = json!({
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "name": "tri", "mesh": 0 }],
        "meshes": [{ "primitives": [primitive] }],
    });
    if materials.as_array().is_some_and(|m| !m.is_empty()) {
        rest["materials"] = materials;
    }
    buffer.document(uri, rest)
}

/// Writes `doc` as `name` (a .gltf) and the buffer bytes as `bin_name` beside it.
pub fn write_gltf(dir: &Path, name: &str, doc: &Value, bin_name: &str, bin: &[u8]) -> PathBuf {
    std::fs::write(dir.join(bin_name), bin).expect("write the .bin");
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec_pretty(doc).expect("serialize")).expect("write the .gltf");
    path
}

/// The message of a parse error, or a panic naming what came instead.
pub fn parse_message(result: penumbra_scene::Result<penumbra_scene::Scene>) -> String {
    match result {
        Err(SceneError::Parse { message, .. }) => message,
        other => panic!("expected a parse error, got {other:?}"),
    }
}

/// The message of a validation error, or a panic naming what came instead.
pub fn invalid_message(result: penumbra_scene::Result<penumbra_scene::Scene>) -> String {
    match result {
        Err(SceneError::Invalid(message)) => message,
        other => panic!("expected an invalid-scene error, got {other:?}"),
    }
}

/// Standard base64 with padding (RFC 4648 §4), for data-URI fixtures.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let word = chunk.iter().enumerate().fold(0u32, |w, (i, &b)| w | u32::from(b) << (16 - 8 * i));
        for i in 0..4 {
            let c = if i <= chunk.len() { ALPHABET[(word >> (18 - 6 * i) & 63) as usize] as char } else { '=' };
            out.push(c);
        }
    }
    out
}

impl Buffer {
    /// A buffer view holding `bytes` (an image file), padded to 4 bytes; returns its index.
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        self.views.push(json!({ "buffer": 0, "byteOffset": self.bytes.len(), "byteLength": bytes.len() }));
        self.bytes.extend_from_slice(bytes);
        self.bytes.resize(self.bytes.len().div_ceil(4) * 4, 0);
        self.views.len() - 1
    }
}

/// One triangle (as [`triangle`]) with TEXCOORD_0 (0, 0), (1, 0), (0, 1) and TEXCOORD_1
/// (0.5, 0.5) at every vertex, drawn once per material of `rest["materials"]` (one node and
/// mesh each); `rest` also holds the textures, images and samplers.
pub fn textured_document(buffer: &mut Buffer, uri: &str, rest: Value) -> Value {
    let (positions, normals, indices) = triangle(buffer);
    let uv0 = buffer.floats(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0], "VEC2");
    let uv1 = buffer.floats(&[0.5; 6], "VEC2");
    let count = rest["materials"].as_array().map_or(0, Vec::len).max(1);
    let attributes = json!({ "POSITION": positions, "NORMAL": normals, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1 });
    let mut doc = json!({
        "scene": 0,
        "scenes": [{ "nodes": (0..count).collect::<Vec<_>>() }],
        "nodes": (0..count).map(|i| json!({ "name": format!("tri {i}"), "mesh": i })).collect::<Vec<_>>(),
        "meshes": (0..count).map(|i| json!({ "primitives": [{ "attributes": attributes, "indices": indices, "material": i }] })).collect::<Vec<_>>(),
    });
    for (key, value) in rest.as_object().expect("an object") {
        doc[key] = value.clone();
    }
    if rest.get("materials").is_none() {
        doc["meshes"][0]["primitives"][0].as_object_mut().unwrap().remove("material");
    }
    buffer.document(uri, doc)
}

/// A PNG file of `texels` (in `color`'s layout, 16-bit samples in native byte order).
pub fn png(width: u32, height: u32, color: image::ExtendedColorType, texels: &[u8]) -> Vec<u8> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(texels, width, height, color).expect("encode a PNG");
    out
}

/// A baseline JPEG file of RGB `texels` at quality 95.
pub fn jpeg(width: u32, height: u32, texels: &[u8]) -> Vec<u8> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 95)
        .write_image(texels, width, height, image::ExtendedColorType::Rgb8)
        .expect("encode a JPEG");
    out
}

/// CRC-32 (ISO 3309, the one PNG chunks carry), bit by bit.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = u32::MAX;
    for &byte in bytes {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A PNG chunk: length, type, data, CRC of type and data.
pub fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let body = [kind.as_slice(), data].concat();
    [&(data.len() as u32).to_be_bytes()[..], &body, &crc32(&body).to_be_bytes()].concat()
}

/// A small real PNG whose IHDR is rewritten (with a valid CRC) to declare `width` × `height`
/// RGBA texels: its few bytes of compressed data would have to inflate to `4 · width ·
/// height` bytes.
pub fn png_declaring(width: u32, height: u32) -> Vec<u8> {
    let real = png(2, 2, image::ExtendedColorType::Rgba8, &[0; 16]);
    // Signature (8) + IHDR length (4) + type (4) + data (13) + CRC (4).
    let mut ihdr = real[16..29].to_vec();
    ihdr[0..4].copy_from_slice(&width.to_be_bytes());
    ihdr[4..8].copy_from_slice(&height.to_be_bytes());
    [&real[..8], &png_chunk(b"IHDR", &ihdr), &real[33..]].concat()
}

/// A small real JPEG whose start-of-frame marker is rewritten to declare `width` × `height`.
pub fn jpeg_declaring(width: u16, height: u16) -> Vec<u8> {
    let mut bytes = jpeg(8, 8, &[128; 192]);
    let sof = bytes.windows(2).position(|w| w == [0xFF, 0xC0]).expect("a baseline JPEG has an SOF0 marker");
    // Marker (2), length (2), precision (1), then height and width, big-endian.
    bytes[sof + 5..sof + 7].copy_from_slice(&height.to_be_bytes());
    bytes[sof + 7..sof + 9].copy_from_slice(&width.to_be_bytes());
    bytes
}

/// Peak memory of this process so far (Linux: VmHWM), in bytes.
pub fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}
