//! Writes a [`Scene`] as binary glTF 2.0 (`.glb`) that any glTF viewer opens and that
//! [`crate::gltf_load`] reads back into the same scene.
//!
//! - One node per mesh with an identity transform (meshes are already in world space), one
//!   primitive each: f32 positions (with min/max), normals, optional uvs (TEXCOORD_0) and
//!   light-map uvs (TEXCOORD_1), u32 indices.
//! - Materials as `pbrMetallicRoughness` (metallic 0, roughness 1) with their alpha in
//!   `baseColorFactor`, `alphaMode` and (for `MASK`) `alphaCutoff`; emission above 1 uses
//!   `KHR_materials_emissive_strength` (factor = emission / max, strength = max).
//! - Images as PNG in the binary buffer (a `bufferView` with `mimeType: image/png`: RGB when
//!   every alpha is 255, else RGBA), so that they load back byte for byte; one sampler per
//!   distinct [`Sampler`], one texture per distinct image and sampler; a material's
//!   `baseColorTexture` with its `texCoord` and, when it is not the identity, its
//!   `KHR_texture_transform`.
//! - Point, spot and directional lights as `KHR_lights_punctual` on their own nodes: color =
//!   power / max, intensity = max; the node's -Z is the light direction.
//! - Area lights are their emissive meshes, so every viewer sees the emitter; the mesh's node
//!   carries `extras.penumbra_area_light` (the light's name and analytic shape) so penumbra
//!   gets the analytic light back. A light's radiance is stored as its mesh's emission.
//! - The scene's name and ambient radiance go to the glTF scene's `extras.penumbra_scene`.
//!
//! Every light's node also carries `extras.penumbra_light_order`, its index in `scene.lights`,
//! so penumbra loads the lights back in their original order (the AOV channels `light0`,
//! `light1`, … keep their meaning); other files give lights in node order.

use std::path::Path;

use glam::{Affine2, Quat, Vec3};
use serde_json::{Value, json};

use crate::model::{AreaLight, AreaShape, Camera, Light, LightKind, Material, Mesh, Projection, Scene};
use crate::texture::{AlphaMode, Filter, Image, Sampler, TextureRef, Wrap};
use crate::{Result, SceneError};

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const TRIANGLES: u32 = 4;
const LIGHTS_EXTENSION: &str = "KHR_lights_punctual";
const EMISSIVE_STRENGTH_EXTENSION: &str = "KHR_materials_emissive_strength";
const TEXTURE_TRANSFORM_EXTENSION: &str = "KHR_texture_transform";
// Sampler enums (glTF 2.0 §5.26, the OpenGL values).
const NEAREST: u32 = 9728;
const LINEAR: u32 = 9729;
const NEAREST_MIPMAP_NEAREST: u32 = 9984;
const LINEAR_MIPMAP_NEAREST: u32 = 9985;
const NEAREST_MIPMAP_LINEAR: u32 = 9986;
const LINEAR_MIPMAP_LINEAR: u32 = 9987;
const CLAMP_TO_EDGE: u32 = 33071;
const MIRRORED_REPEAT: u32 = 33648;
const REPEAT: u32 = 10497;

/// Name of the node extras key holding an area light's analytic shape.
pub const AREA_LIGHT_EXTRAS: &str = "penumbra_area_light";
/// Name of the node extras key holding a light's index in `scene.lights`.
pub const LIGHT_ORDER_EXTRAS: &str = "penumbra_light_order";
/// Name of the scene extras key holding the scene's name and ambient radiance.
pub const SCENE_EXTRAS: &str = "penumbra_scene";

/// The scene as a `.glb` file's bytes. Expects a validated scene (finite values, every mesh
/// with triangles); see [`crate::validate::validate`].
pub fn export_glb(scene: &Scene) -> Vec<u8> {
    let mut bin = BinaryBuffer::default();
    let meshes: Vec<Value> = scene.meshes.iter().map(|m| mesh_json(m, &mut bin)).collect();
    let mut nodes: Vec<Value> =
        scene.meshes.iter().enumerate().map(|(i, m)| json!({ "name": m.name, "mesh": i })).collect();
    for (order, light) in scene.lights.iter().enumerate() {
        if let LightKind::Area(area) = &light.kind {
            warn_if_material_differs(scene, &light.name, area);
            if let Some(node) = nodes.get_mut(area.mesh) {
                node["extras"] = json!({
                    AREA_LIGHT_EXTRAS: area_light_extras(&light.name, &area.shape),
                    LIGHT_ORDER_EXTRAS: order,
                });
            }
        }
    }
    let mut lights = Vec::new();
    for (order, light) in scene.lights.iter().enumerate() {
        if let Some(punctual) = Punctual::of(light) {
            let mut node = punctual.node(&light.name, lights.len());
            node["extras"] = json!({ LIGHT_ORDER_EXTRAS: order });
            nodes.push(node);
            lights.push(punctual.light_json(&light.name));
        }
    }
    let cameras: Vec<Value> = scene.cameras.iter().map(camera_json).collect();
    for (i, camera) in scene.cameras.iter().enumerate() {
        nodes.push(camera_node(camera, i));
    }

    let images: Vec<Value> = scene.images.iter().map(|image| image_json(image, &mut bin)).collect();
    let textures = TextureTable::of(&scene.materials);
    let materials: Vec<Value> = scene.materials.iter().map(|m| material_json(m, &textures)).collect();

    let mut extensions_used = Vec::new();
    let mut root = json!({
        "asset": { "version": "2.0", "generator": "penumbra" },
        "scene": 0,
        "scenes": [{
            "name": scene.name,
            "nodes": (0..nodes.len()).collect::<Vec<_>>(),
            "extras": { SCENE_EXTRAS: { "name": scene.name, "ambient": vec3(scene.ambient) } },
        }],
        "nodes": nodes,
        "materials": materials,
        "meshes": meshes,
        "images": images,
        "samplers": textures.samplers.iter().map(sampler_json).collect::<Vec<_>>(),
        "textures": textures.pairs.iter().map(|&(image, sampler)| json!({ "source": image, "sampler": sampler })).collect::<Vec<_>>(),
    });
    if scene.materials.iter().any(|m| m.emission.max_element() > 1.0) {
        extensions_used.push(EMISSIVE_STRENGTH_EXTENSION);
    }
    if scene.materials.iter().filter_map(|m| m.base_color_texture.as_ref()).any(|t| t.transform != Affine2::IDENTITY) {
        extensions_used.push(TEXTURE_TRANSFORM_EXTENSION);
    }
    if !lights.is_empty() {
        extensions_used.push(LIGHTS_EXTENSION);
        root["extensions"] = json!({ LIGHTS_EXTENSION: { "lights": lights } });
    }
    if !extensions_used.is_empty() {
        root["extensionsUsed"] = json!(extensions_used);
    }
    if !cameras.is_empty() {
        root["cameras"] = json!(cameras);
    }
    if !bin.data.is_empty() {
        root["buffers"] = json!([{ "byteLength": bin.data.len() }]);
        root["bufferViews"] = json!(bin.views);
        root["accessors"] = json!(bin.accessors);
    }
    // Top-level glTF arrays, when present, must not be empty. A scene's `nodes` stays, even
    // empty: the gltf crate requires it.
    remove_empty_arrays(&mut root);
    glb_container(&serde_json::to_vec(&root).expect("a JSON value always serializes"), &bin.data)
}

fn remove_empty_arrays(object: &mut Value) {
    if let Some(fields) = object.as_object_mut() {
        fields.retain(|_, v| v.as_array().is_none_or(|a| !a.is_empty()));
    }
}

/// Writes [`export_glb`]'s bytes to `path`.
pub fn write_glb(scene: &Scene, path: &Path) -> Result<()> {
    std::fs::write(path, export_glb(scene)).map_err(|error| SceneError::Write { path: path.to_path_buf(), error })
}

fn vec3(v: Vec3) -> [f32; 3] {
    v.to_array()
}

/// The binary chunk and the views and accessors into it.
#[derive(Default)]
struct BinaryBuffer {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl BinaryBuffer {
    /// Appends 4-byte little-endian words as one buffer view with one accessor; returns the
    /// accessor's index.
    fn push(&mut self, words: impl Iterator<Item = [u8; 4]>, target: u32, mut accessor: Value) -> usize {
        let offset = self.data.len();
        self.data.extend(words.flatten());
        self.views.push(
            json!({ "buffer": 0, "byteOffset": offset, "byteLength": self.data.len() - offset, "target": target }),
        );
        accessor["bufferView"] = json!(self.views.len() - 1);
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// Appends an image file's bytes as one buffer view, padded to 4 bytes so the views after
    /// it stay aligned; returns the view's index.
    fn push_image(&mut self, bytes: &[u8]) -> usize {
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        self.views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() }));
        self.data.resize(self.data.len().div_ceil(4) * 4, 0);
        self.views.len() - 1
    }

    fn push_floats<const N: usize>(&mut self, items: &[[f32; N]], type_name: &str, with_bounds: bool) -> usize {
        let mut accessor = json!({ "componentType": FLOAT, "count": items.len(), "type": type_name });
        if with_bounds {
            let mut min = [f32::INFINITY; N];
            let mut max = [f32::NEG_INFINITY; N];
            for item in items {
                for k in 0..N {
                    min[k] = min[k].min(item[k]);
                    max[k] = max[k].max(item[k]);
                }
            }
            accessor["min"] = json!(&min[..]);
            accessor["max"] = json!(&max[..]);
        }
        let words = items.iter().flatten().map(|f| f.to_le_bytes());
        self.push(words, ARRAY_BUFFER, accessor)
    }

    fn push_indices(&mut self, triangles: &[[u32; 3]]) -> usize {
        let accessor = json!({ "componentType": UNSIGNED_INT, "count": 3 * triangles.len(), "type": "SCALAR" });
        self.push(triangles.iter().flatten().map(|i| i.to_le_bytes()), ELEMENT_ARRAY_BUFFER, accessor)
    }
}

fn mesh_json(mesh: &Mesh, bin: &mut BinaryBuffer) -> Value {
    let positions: Vec<[f32; 3]> = mesh.ws_positions.iter().map(|p| p.to_array()).collect();
    let normals: Vec<[f32; 3]> = mesh.ws_normals.iter().map(|n| n.to_array()).collect();
    let mut attributes = json!({
        "POSITION": bin.push_floats(&positions, "VEC3", true),
        "NORMAL": bin.push_floats(&normals, "VEC3", false),
    });
    if let Some(uvs) = &mesh.uvs {
        let uvs: Vec<[f32; 2]> = uvs.iter().map(|uv| uv.to_array()).collect();
        attributes["TEXCOORD_0"] = json!(bin.push_floats(&uvs, "VEC2", false));
    }
    if let Some(uvs) = &mesh.lightmap_uvs {
        let uvs: Vec<[f32; 2]> = uvs.iter().map(|uv| uv.to_array()).collect();
        attributes["TEXCOORD_1"] = json!(bin.push_floats(&uvs, "VEC2", false));
    }
    json!({
        "name": mesh.name,
        "primitives": [{
            "attributes": attributes,
            "indices": bin.push_indices(&mesh.triangles),
            "material": mesh.material,
            "mode": TRIANGLES,
        }],
    })
}

fn material_json(material: &Material, textures: &TextureTable) -> Value {
    let c = material.base_color;
    let mut value = json!({
        "name": material.name,
        "pbrMetallicRoughness": { "baseColorFactor": [c.x, c.y, c.z, material.alpha], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
        "doubleSided": material.double_sided,
    });
    if let Some(texture) = &material.base_color_texture {
        let mut info = json!({ "index": textures.index(texture), "texCoord": texture.tex_coord });
        if let Some(transform) = texture_transform_json(texture.transform, &material.name) {
            info["extensions"] = json!({ TEXTURE_TRANSFORM_EXTENSION: transform });
        }
        value["pbrMetallicRoughness"]["baseColorTexture"] = info;
    }
    match material.alpha_mode {
        AlphaMode::Opaque => {}
        AlphaMode::Mask => {
            value["alphaMode"] = json!("MASK");
            value["alphaCutoff"] = json!(material.alpha_cutoff);
        }
        AlphaMode::Blend => value["alphaMode"] = json!("BLEND"),
    }
    let strength = material.emission.max_element();
    if strength > 1.0 {
        value["emissiveFactor"] = json!(vec3(material.emission / strength));
        value["extensions"] = json!({ EMISSIVE_STRENGTH_EXTENSION: { "emissiveStrength": strength } });
    } else if strength > 0.0 {
        value["emissiveFactor"] = json!(vec3(material.emission));
    }
    value
}

/// The glTF samplers and textures the materials need: one sampler per distinct [`Sampler`],
/// one texture per distinct (image, sampler) pair, in the order materials first use them.
struct TextureTable {
    samplers: Vec<Sampler>,
    /// (image, index into `samplers`) per glTF texture.
    pairs: Vec<(usize, usize)>,
}

impl TextureTable {
    fn of(materials: &[Material]) -> TextureTable {
        let mut table = TextureTable { samplers: Vec::new(), pairs: Vec::new() };
        for texture in materials.iter().filter_map(|m| m.base_color_texture.as_ref()) {
            let sampler = match table.samplers.iter().position(|s| *s == texture.sampler) {
                Some(i) => i,
                None => {
                    table.samplers.push(texture.sampler);
                    table.samplers.len() - 1
                }
            };
            if !table.pairs.contains(&(texture.image, sampler)) {
                table.pairs.push((texture.image, sampler));
            }
        }
        table
    }

    /// The glTF texture of `texture`'s image and sampler.
    fn index(&self, texture: &TextureRef) -> usize {
        let sampler = self.samplers.iter().position(|s| *s == texture.sampler);
        let found = self.pairs.iter().position(|&(image, s)| image == texture.image && Some(s) == sampler);
        found.expect("TextureTable::of saw every material's texture")
    }
}

fn sampler_json(sampler: &Sampler) -> Value {
    let filter = |f: Filter| if f == Filter::Nearest { NEAREST } else { LINEAR };
    let min_filter = match (sampler.min_filter, sampler.mipmap_filter) {
        (min, None) => filter(min),
        (Filter::Nearest, Some(Filter::Nearest)) => NEAREST_MIPMAP_NEAREST,
        (Filter::Linear, Some(Filter::Nearest)) => LINEAR_MIPMAP_NEAREST,
        (Filter::Nearest, Some(Filter::Linear)) => NEAREST_MIPMAP_LINEAR,
        (Filter::Linear, Some(Filter::Linear)) => LINEAR_MIPMAP_LINEAR,
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => REPEAT,
        Wrap::ClampToEdge => CLAMP_TO_EDGE,
        Wrap::MirroredRepeat => MIRRORED_REPEAT,
    };
    json!({ "magFilter": filter(sampler.mag_filter), "minFilter": min_filter, "wrapS": wrap(sampler.wrap_s), "wrapT": wrap(sampler.wrap_t) })
}

/// The image as a PNG in the binary buffer.
fn image_json(image: &Image, bin: &mut BinaryBuffer) -> Value {
    let png = crate::image_file::encode_png(image.width, image.height, &image.rgba8, image.uniform_alpha == Some(255))
        .expect("a validated image's texels encode");
    json!({ "name": image.name, "bufferView": bin.push_image(&png), "mimeType": "image/png" })
}

/// `KHR_texture_transform`'s offset, rotation and scale for `transform`; `None` for the
/// identity. The extension has no shear: a transform with shear is written as the nearest
/// rotation and scale, with a warning.
fn texture_transform_json(transform: Affine2, material: &str) -> Option<Value> {
    if transform == Affine2::IDENTITY {
        return None;
    }
    let (scale, angle, offset) = transform.to_scale_angle_translation();
    let written = Affine2::from_scale_angle_translation(scale, angle, offset);
    let tolerance = 1e-5 * transform.matrix2.abs().to_cols_array().iter().fold(1.0f32, |m, &x| m.max(x));
    if !written.abs_diff_eq(transform, tolerance) {
        log::warn!("material '{material}': its texture transform has shear, which KHR_texture_transform cannot hold; written without it.");
    }
    // glTF's rotation r turns coordinates by glam's angle −r (see the loader).
    Some(json!({ "offset": offset.to_array(), "rotation": -angle, "scale": scale.to_array() }))
}

fn area_light_extras(name: &str, shape: &AreaShape) -> Value {
    match *shape {
        AreaShape::Rect { center, u_half, v_half } => {
            json!({ "name": name, "shape": "rect", "center": vec3(center), "u_half": vec3(u_half), "v_half": vec3(v_half) })
        }
        AreaShape::Disk { center, normal, radius } => {
            json!({ "name": name, "shape": "disk", "center": vec3(center), "normal": vec3(normal), "radius": radius })
        }
        AreaShape::Sphere { center, radius } => {
            json!({ "name": name, "shape": "sphere", "center": vec3(center), "radius": radius })
        }
        AreaShape::Mesh => json!({ "name": name, "shape": "mesh" }),
    }
}

/// glTF keeps an area light's radiance and sidedness only as its mesh's material: say so when
/// the light and the material disagree.
fn warn_if_material_differs(scene: &Scene, light_name: &str, area: &AreaLight) {
    let material = scene.meshes.get(area.mesh).and_then(|m| scene.materials.get(m.material));
    if let Some(material) = material
        && (material.emission != area.radiance || material.double_sided != area.two_sided)
    {
        log::warn!(
            "area light '{light_name}' (radiance {}, two-sided {}) differs from its mesh's material \
             (emission {}, double-sided {}); the glTF file keeps the material's values.",
            area.radiance,
            area.two_sided,
            material.emission,
            material.double_sided
        );
    }
}

/// The glTF view of a point, spot or directional light.
struct Punctual {
    type_name: &'static str,
    power: Vec3,
    ws_position: Vec3,
    ws_direction: Option<Vec3>,
    cones: Option<(f32, f32)>,
}

impl Punctual {
    /// `None` for area lights, which are exported as emissive meshes.
    fn of(light: &Light) -> Option<Punctual> {
        let punctual = match light.kind {
            LightKind::Directional { ws_direction, irradiance } => Punctual {
                type_name: "directional",
                power: irradiance,
                ws_position: Vec3::ZERO,
                ws_direction: Some(ws_direction),
                cones: None,
            },
            LightKind::Point { ws_position, intensity } => {
                Punctual { type_name: "point", power: intensity, ws_position, ws_direction: None, cones: None }
            }
            LightKind::Spot { ws_position, ws_direction, intensity, inner_cone, outer_cone } => Punctual {
                type_name: "spot",
                power: intensity,
                ws_position,
                ws_direction: Some(ws_direction),
                cones: Some((inner_cone, outer_cone)),
            },
            LightKind::Area(_) => return None,
        };
        Some(punctual)
    }

    fn light_json(&self, name: &str) -> Value {
        // glTF light color is normalized and the intensity carries the magnitude.
        let max = self.power.max_element();
        let (color, intensity) = if max > 0.0 { (self.power / max, max) } else { (Vec3::ONE, 0.0) };
        let mut value = json!({ "name": name, "type": self.type_name, "color": vec3(color), "intensity": intensity });
        if let Some((inner, outer)) = self.cones {
            value["spot"] = json!({ "innerConeAngle": inner, "outerConeAngle": outer });
        }
        value
    }

    /// A node whose -Z axis is the light's direction (glTF lights shine down their local -Z).
    fn node(&self, name: &str, light_index: usize) -> Value {
        let rotation =
            self.ws_direction.map_or(Quat::IDENTITY, |d| Quat::from_rotation_arc(Vec3::NEG_Z, d.normalize()));
        json!({
            "name": name,
            "translation": vec3(self.ws_position),
            "rotation": rotation.to_array(),
            "extensions": { LIGHTS_EXTENSION: { "light": light_index } },
        })
    }
}

fn camera_json(camera: &Camera) -> Value {
    match camera.projection {
        Projection::Perspective { yfov, aspect, znear, zfar } => {
            let mut perspective = json!({ "yfov": yfov, "znear": znear });
            if let Some(aspect) = aspect {
                perspective["aspectRatio"] = json!(aspect);
            }
            if let Some(zfar) = zfar {
                perspective["zfar"] = json!(zfar);
            }
            json!({ "name": camera.name, "type": "perspective", "perspective": perspective })
        }
        Projection::Orthographic { xmag, ymag, znear, zfar } => json!({
            "name": camera.name,
            "type": "orthographic",
            "orthographic": { "xmag": xmag, "ymag": ymag, "znear": znear, "zfar": zfar },
        }),
    }
}

fn camera_node(camera: &Camera, camera_index: usize) -> Value {
    let (_, rotation, translation) = camera.world_from_camera.to_scale_rotation_translation();
    json!({
        "name": camera.name,
        "camera": camera_index,
        "translation": vec3(translation),
        "rotation": rotation.normalize().to_array(),
    })
}

/// The GLB container (glTF 2.0 §4.4): 12-byte header, JSON chunk padded with spaces, optional
/// BIN chunk padded with zeros; chunks are 4-byte aligned.
fn glb_container(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let padded = |len: usize| len.div_ceil(4) * 4;
    let json_len = padded(json.len());
    let bin_len = padded(bin.len());
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.resize(20 + json_len, b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.resize(total, 0);
    }
    out
}
