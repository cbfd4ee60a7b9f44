//! Wavefront OBJ loader (with its MTL libraries), through `tobj`: polygons are triangulated
//! and vertices given a single index. MTL `Kd` is the base color and `Ke` the emitted radiance;
//! emissive materials make their meshes area lights, as in [`crate::gltf_load`]. OBJ has no
//! lights or cameras.
//!
//! Textures and alpha, the convention of Sponza-like scenes (see [`maps`] for the files):
//! - `map_Kd` is the base colour texture (its rgb multiplies `Kd`), read through glTF's
//!   default sampler (linear, mipmapped, repeat) from the `vt` coordinates; relative to the
//!   MTL's folder and inside the OBJ's, like the MTL.
//! - `map_d` is the alpha (its alpha channel, or its first channel when it has none): the
//!   material is a cut-out (`Mask`, cutoff 0.5; `d` is then ignored). With a `map_Kd` too, the
//!   two become one RGBA image.
//! - Without `map_d`, `d` < 1 (or `Tr` > 0, read as `d` = 1 − `Tr` when there is no `d`)
//!   makes the material translucent (`Blend`) with alpha `d`.
//! - Cut-out and translucent materials are double-sided: MTL has no sidedness, and leaf cards
//!   and panes are seen from both sides.

mod maps;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use crate::model::{AreaLight, AreaShape, Light, LightKind, Material, Mesh, Scene};
use crate::texture::{AlphaMode, Image, Sampler, TextureRef};
use crate::{LoadOptions, Result, SceneError, paths, shapes};

/// Base color of faces without a material, and of MTL materials without `Kd`.
const DEFAULT_BASE_COLOR: f32 = 0.8;

/// A UTF-8 byte-order mark, which some editors write at the start of text files.
const BOM: &[u8] = b"\xef\xbb\xbf";

/// Loads an `.obj` file (and the `.mtl` files it names, relative to it and inside its folder
/// unless `options` allow otherwise) into an (unvalidated) scene. A missing or malformed MTL
/// library is a warning: its faces get a grey material.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Scene> {
    let file = crate::read_file(path)?;
    let bytes = file.strip_prefix(BOM).unwrap_or(&file);
    let parse_error = |message: String| SceneError::Parse { path: path.to_path_buf(), message };
    check_vertices(bytes).map_err(parse_error)?;
    check_face_indices(bytes).map_err(parse_error)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    // An MTL outside the folder is an error, not a grey fallback: remembered past tobj's callback.
    let refused = std::cell::RefCell::new(None);
    // Each MTL's folder (as the OBJ names it) and material count, in the order tobj appends
    // their materials.
    let libraries = std::cell::RefCell::new(Vec::new());
    let load_mtl = |mtl: &Path| {
        let name = mtl.to_string_lossy();
        match paths::resolve(base_dir, &name, options.allow_outside_paths, &format!("material library '{name}'")) {
            Ok(file) => {
                let text = std::fs::read(&file).map_err(|_| tobj::LoadError::OpenFileFailed)?;
                if let Err(message) = check_colours(&text) {
                    log::warn!("{}: {message}", file.display());
                    return Err(tobj::LoadError::MaterialParseError);
                }
                let loaded = tobj::load_mtl_buf(&mut text.strip_prefix(BOM).unwrap_or(&text))?;
                libraries.borrow_mut().push((mtl.parent().unwrap_or(Path::new("")).to_path_buf(), loaded.0.len()));
                Ok(loaded)
            }
            Err(message) => {
                *refused.borrow_mut() = Some(message);
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    };
    let (models, materials) = tobj::load_obj_buf(&mut &bytes[..], &tobj::GPU_LOAD_OPTIONS, load_mtl)
        .map_err(|e| parse_error(format!("malformed OBJ: {}", sentence(&e.to_string()))))?;
    if let Some(message) = refused.into_inner() {
        return Err(parse_error(message));
    }
    let materials = materials.unwrap_or_else(|e| {
        log::warn!("{}: cannot load its MTL materials ({e}); using grey.", path.display());
        Vec::new()
    });

    let (materials, images) = materials_and_maps(&materials, libraries.into_inner(), base_dir, options).map_err(parse_error)?;
    let mut scene = Scene {
        name: path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        materials,
        images,
        ..Default::default()
    };
    let mut default_material = None;
    for (i, model) in models.into_iter().enumerate() {
        let name = if model.name.is_empty() { format!("object {i}") } else { model.name };
        let m = model.mesh;
        if m.indices.is_empty() {
            log::warn!("{}: object '{name}' has no faces; skipped.", path.display());
            continue;
        }
        let vertex_count = m.positions.len() / 3;
        if let Some(bad) = m.indices.iter().find(|&&i| i as usize >= vertex_count) {
            return Err(parse_error(format!(
                "object '{name}': index {bad} is out of range for its {vertex_count} vertices."
            )));
        }
        let material = match m.material_id.filter(|&id| id < scene.materials.len()) {
            Some(id) => id,
            None => *default_material.get_or_insert_with(|| {
                scene.materials.push(grey("default"));
                scene.materials.len() - 1
            }),
        };
        let ws_positions: Vec<Vec3> = m.positions.chunks_exact(3).map(Vec3::from_slice).collect();
        let ws_normals: Vec<Vec3> = if m.normals.len() == m.positions.len() {
            m.normals.chunks_exact(3).map(Vec3::from_slice).collect()
        } else {
            Vec::new()
        };
        // OBJ's v axis points up the image, glTF's (penumbra's) down.
        let uvs = (m.texcoords.len() == 2 * vertex_count)
            .then(|| m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], 1.0 - t[1])).collect());
        let triangles = m.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        let mut mesh = Mesh { name: name.clone(), ws_positions, ws_normals, uvs, lightmap_uvs: None, triangles, material };
        if mesh.ws_normals.is_empty() {
            shapes::flat_shade(&mut mesh);
        }
        scene.meshes.push(mesh);
        let emission = scene.materials[material].emission;
        if emission.max_element() > 0.0 {
            let area = AreaLight {
                shape: AreaShape::Mesh,
                radiance: emission,
                two_sided: false,
                mesh: scene.meshes.len() - 1,
            };
            scene.lights.push(Light { name, kind: LightKind::Area(area) });
        }
    }
    Ok(scene)
}

/// `text` as one sentence: its lines joined, ending in exactly one full stop.
pub(crate) fn sentence(text: &str) -> String {
    let joined = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ");
    format!("{}.", joined.trim_end_matches('.'))
}

/// Every `v` line's coordinates must be finite, checked before tobj re-indexes the vertices, so
/// that the error names the vertex as the file numbers it (from 1, as faces do) and its line.
fn check_vertices(bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    let mut vertex = 0;
    for (line, content) in text.lines().enumerate() {
        let mut words = content.split_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        vertex += 1;
        let coordinates: Vec<&str> = words.take(3).collect();
        let bad = coordinates.iter().any(|w| w.parse::<f32>().is_ok_and(|x| !x.is_finite()));
        if bad {
            return Err(format!("vertex {vertex} (line {}) has a non-finite position ({}).", line + 1, coordinates.join(", ")));
        }
    }
    Ok(())
}

/// Refuses a face, line or point whose position, texture coordinate or normal index is out of
/// range: a negative (relative) index reaching before the first of its kind read so far, or a
/// positive one beyond all of its kind in the file. tobj 4.0 resolves such indices with wrapping
/// arithmetic and then panics indexing its arrays (found by the `obj_mtl` fuzz target:
/// `f -3/-2` before any `vt`). Tokens that are not integers are left to tobj's own error.
fn check_face_indices(bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    const KINDS: [(&str, &str); 3] = [("v", "position"), ("vt", "texture coordinate"), ("vn", "normal")];
    let mut totals = [0i64; 3];
    for content in text.lines() {
        if let Some(k) = content.split_whitespace().next().and_then(|w| KINDS.iter().position(|(key, _)| *key == w)) {
            totals[k] += 1;
        }
    }
    let mut so_far = [0i64; 3];
    for (line, content) in text.lines().enumerate() {
        let mut words = content.split_whitespace();
        match words.next() {
            Some(key) if let Some(k) = KINDS.iter().position(|(kind, _)| *kind == key) => so_far[k] += 1,
            Some("f" | "l" | "p") => {
                for vertex in words {
                    for (k, index) in vertex.split('/').enumerate().take(3) {
                        let Ok(index) = index.parse::<i64>() else { continue };
                        if (index < 0 && -index > so_far[k]) || index > totals[k] {
                            let (count, when) = if index < 0 { (so_far[k], "read so far") } else { (totals[k], "in the file") };
                            return Err(format!("malformed OBJ: line {}: the {} index {index} is out of range for the {count} {}s {when}.", line + 1, KINDS[k].1, KINDS[k].1));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Refuses an MTL colour (`Ka`, `Kd`, `Ks`, `Ke`) with fewer than three values, which tobj 4.0
/// unwraps and panics on (found by the `obj_mtl` fuzz target: `Kd 0.`).
fn check_colours(bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    for (line, content) in text.lines().enumerate() {
        let mut words = content.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next()
            && words.count() < 3
        {
            return Err(format!("line {}: the colour '{key}' needs three numbers, got '{}'", line + 1, content.trim()));
        }
    }
    Ok(())
}

fn grey(name: &str) -> Material {
    Material {
        name: name.to_string(),
        base_color: Vec3::splat(DEFAULT_BASE_COLOR),
        emission: Vec3::ZERO,
        double_sided: false,
        ..Default::default()
    }
}

/// The MTL materials and the images of their maps; `libraries` holds each MTL's folder (as the
/// OBJ names it) and material count, in the order of `materials`.
fn materials_and_maps(materials: &[tobj::Material], libraries: Vec<(PathBuf, usize)>, base_dir: &Path, options: &LoadOptions) -> Result<(Vec<Material>, Vec<Image>), String> {
    let folders = libraries.into_iter().flat_map(|(folder, count)| std::iter::repeat_n(folder, count));
    let mut maps = maps::Maps::new(base_dir, options);
    let materials = materials
        .iter()
        .zip(folders.chain(std::iter::repeat(PathBuf::new())))
        .map(|(m, folder)| material(m, &folder, &mut maps))
        .collect::<Result<Vec<_>, String>>()?;
    Ok((materials, maps.images))
}

/// An MTL material; `folder` is its MTL's (relative to the OBJ's), which its maps are
/// relative to.
fn material(m: &tobj::Material, folder: &Path, maps: &mut maps::Maps) -> Result<Material, String> {
    let what = format!("material '{}'", m.name);
    let mut material = Material {
        base_color: m.diffuse.map_or(Vec3::splat(DEFAULT_BASE_COLOR), Vec3::from),
        emission: m.emissive.map_or(Vec3::ZERO, Vec3::from),
        ..grey(&m.name)
    };
    let read = maps.material(folder, m.diffuse_texture.as_deref(), m.dissolve_texture.as_deref(), &what)?;
    if let Some(read) = &read {
        material.base_color_texture = Some(TextureRef::new(read.image, Sampler::default()));
    }
    if read.as_ref().is_some_and(|r| r.has_alpha_map) {
        material.alpha_mode = AlphaMode::Mask;
        material.double_sided = true;
    } else if let Some(alpha) = dissolve(m, &what).filter(|&d| d < 1.0 || d.is_nan()) {
        material.alpha = alpha;
        material.alpha_mode = AlphaMode::Blend;
        material.double_sided = true;
    }
    Ok(material)
}

/// The material's `d`, or 1 − its `Tr` when it has no `d`.
fn dissolve(m: &tobj::Material, what: &str) -> Option<f32> {
    m.dissolve.or_else(|| {
        let tr = m.unknown_param.get("Tr")?;
        match tr.trim().parse::<f32>() {
            Ok(tr) => Some(1.0 - tr),
            Err(_) => {
                log::warn!("{what}: its Tr '{tr}' is not a number; ignored.");
                None
            }
        }
    })
}
