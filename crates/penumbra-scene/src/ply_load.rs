//! Stanford PLY loader (ASCII, binary little- and big-endian) through `ply-rs-bw`: vertex
//! `x y z` with optional `nx ny nz`; faces from a `vertex_indices` (or `vertex_index`) list,
//! fan-triangulated. PLY has no materials: the mesh gets one 0.8 grey material.

use std::path::Path;

use glam::Vec3;
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Encoding, Property, PropertyType, ScalarType};

use crate::model::{Material, Mesh, Scene};
use crate::{Result, SceneError, shapes};

/// The triangles of a PLY file as stored, before normals are made up for it.
#[derive(Clone, Debug, PartialEq)]
pub struct PlyMesh {
    pub positions: Vec<Vec3>,
    /// Per-vertex normals, when the file has `nx ny nz`.
    pub normals: Option<Vec<Vec3>>,
    pub triangles: Vec<[u32; 3]>,
}

/// Loads a `.ply` file as a one-mesh scene; flat normals when the file has none.
pub fn load(path: &Path) -> Result<Scene> {
    let bytes = crate::read_file(path)?;
    let ply = parse(&bytes, path)?;
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut mesh = Mesh {
        name: name.clone(),
        ws_positions: ply.positions,
        ws_normals: ply.normals.unwrap_or_default(),
        uvs: None,
        lightmap_uvs: None,
        triangles: ply.triangles,
        material: 0,
    };
    if mesh.ws_normals.is_empty() {
        shapes::flat_shade(&mut mesh);
    }
    let material =
        Material { name: "default".into(), base_color: Vec3::splat(0.8), emission: Vec3::ZERO, double_sided: false, ..Default::default() };
    Ok(Scene { name, meshes: vec![mesh], materials: vec![material], ..Default::default() })
}

/// Parses PLY bytes; `path` only names the source in errors. Indices are checked against the
/// vertex count.
pub fn parse(bytes: &[u8], path: &Path) -> Result<PlyMesh> {
    let parse_error = |message: String| SceneError::Parse { path: path.to_path_buf(), message };
    check_counts(bytes).map_err(parse_error)?;
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut &bytes[..])
        .map_err(|e| parse_error(format!("malformed PLY: {}", crate::obj_load::sentence(&e.to_string()))))?;
    let vertices =
        ply.payload.get("vertex").ok_or_else(|| parse_error("the PLY file has no 'vertex' element.".into()))?;
    let faces = ply
        .payload
        .get("face")
        .ok_or_else(|| parse_error("the PLY file has no 'face' element (point clouds are not supported).".into()))?;

    let scalar = |v: &DefaultElement, i: usize, key: &str| -> Result<Option<f32>> {
        match v.get(key) {
            None => Ok(None),
            Some(p) => p
                .to_f32_lossy()
                .map(Some)
                .ok_or_else(|| parse_error(format!("vertex {i}: property '{key}' is a list, not a number."))),
        }
    };
    let vec3 = |v: &DefaultElement, i: usize, keys: [&str; 3]| -> Result<Option<Vec3>> {
        let [x, y, z] = [scalar(v, i, keys[0])?, scalar(v, i, keys[1])?, scalar(v, i, keys[2])?];
        Ok(x.zip(y).zip(z).map(|((x, y), z)| Vec3::new(x, y, z)))
    };
    let mut positions = Vec::with_capacity(vertices.len());
    let mut normals = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        let p = vec3(v, i, ["x", "y", "z"])?.ok_or_else(|| parse_error(format!("vertex {i} lacks one of x, y, z.")))?;
        // Checked here, before flat shading renumbers the vertices.
        if !p.is_finite() {
            return Err(parse_error(format!("vertex {i} has a non-finite position ({}, {}, {}).", p.x, p.y, p.z)));
        }
        positions.push(p);
        if let Some(n) = vec3(v, i, ["nx", "ny", "nz"])? {
            normals.push(n);
        }
    }
    let normals = (normals.len() == positions.len() && !normals.is_empty()).then_some(normals);

    let mut triangles = Vec::with_capacity(faces.len());
    let mut small_faces = 0;
    for (f, face) in faces.iter().enumerate() {
        let list = face.get("vertex_indices").or_else(|| face.get("vertex_index"));
        let indices = list.and_then(Property::to_u32_list).ok_or_else(|| {
            parse_error(format!("face {f} has no non-negative integer 'vertex_indices' (or 'vertex_index') list."))
        })?;
        if let Some(bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(parse_error(format!(
                "face {f}: vertex index {bad} is out of range for {} vertices.",
                positions.len()
            )));
        }
        if indices.len() < 3 {
            small_faces += 1;
        }
        // A convex polygon's fan (v0, vi, vi+1) keeps its winding.
        triangles.extend((1..indices.len().saturating_sub(1)).map(|i| [indices[0], indices[i], indices[i + 1]]));
    }
    if small_faces > 0 {
        log::warn!("{}: skipped {small_faces} faces with fewer than 3 vertices.", path.display());
    }
    Ok(PlyMesh { positions, normals, triangles })
}

/// Refuses a header whose element counts the data after it cannot hold, before the parser
/// makes room for them: each entry takes at least its fixed binary size (a list at least its
/// count), or in ASCII a character and a separator a property (a line for an empty element).
/// Found by the `ply` fuzz target: `element face 66666660` with no properties parsed 66 M
/// empty faces from no bytes at all, and held gigabytes.
fn check_counts(bytes: &[u8]) -> Result<(), String> {
    let Ok(header) = Parser::<DefaultElement>::new().read_ply_header(&mut &bytes[..]) else {
        // The full parse reports what is wrong with the header.
        return Ok(());
    };
    let end = bytes.windows(10).position(|w| w == b"end_header").map_or(bytes.len(), |at| at + 10);
    let data = bytes.len().saturating_sub(end) as u128;
    let size = |t: &ScalarType| match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    };
    for element in header.elements.values() {
        let least: u128 = match header.encoding {
            Encoding::Ascii => (2 * element.properties.len() as u128).max(1),
            Encoding::BinaryBigEndian | Encoding::BinaryLittleEndian => (element.properties.values())
                .map(|p| match &p.data_type {
                    PropertyType::Scalar(t) => size(t),
                    PropertyType::List(count, _) => size(count),
                })
                .sum(),
        };
        if element.count as u128 * least.max(1) > data {
            return Err(format!(
                "malformed PLY: element '{}' declares {} entries, more than the {data} bytes after the header can hold; the file is truncated or its header is wrong.",
                element.name, element.count
            ));
        }
    }
    Ok(())
}
