//! glTF 2.0 loader for `.gltf` (embedded data URIs or external buffers) and `.glb` files.
//!
//! The default scene (else the first) is flattened to world space: positions by each node's
//! world matrix, normals by its inverse transpose, and the winding reversed under mirroring
//! transforms so front faces stay front. Each primitive becomes a [`Mesh`]; emissive ones also become area lights, analytic when the
//! node's `extras.penumbra_area_light` says so (see [`crate::gltf_export`]), else mesh lights
//! (as Mitsuba and pbrt treat emissive glTF surfaces). `KHR_lights_punctual` candela and lux
//! are read as W/sr and W/m². Materials keep `baseColorFactor` (its alpha too), `alphaMode`,
//! `alphaCutoff`, `doubleSided` and their `baseColorTexture` (PNG or JPEG by `uri`, `data:` URI
//! or `bufferView`, its sampler, `texCoord` 0 or 1 and `KHR_texture_transform`; see
//! [`textures`]); the other texture slots are ignored with one warning. Malformed files are
//! errors, never panics.

mod accessor;
mod container;
mod textures;

use std::path::Path;

use glam::{Mat3, Mat4, Quat, Vec2, Vec3};
use gltf::Semantic;
use gltf::mesh::Mode;
use serde_json::Value;

use crate::gltf_export::{AREA_LIGHT_EXTRAS, LIGHT_ORDER_EXTRAS, SCENE_EXTRAS};
use crate::model::{AreaLight, AreaShape, Camera, Light, LightKind, Material, Mesh, Projection, Scene};
use crate::texture::AlphaMode;
use crate::{LoadOptions, Result, SceneError, shapes};

/// Required extensions a file may declare: penumbra implements these (and ignores the
/// `KHR_materials_*` shading ones without misreading geometry or light). A file that requires
/// an image format extension (`KHR_texture_basisu`, `EXT_texture_webp`) has textures penumbra
/// cannot decode and no fallback: it is refused.
const ACCEPTED_REQUIRED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_mesh_quantization", "KHR_texture_transform"];

/// Loads a `.gltf` or `.glb` file into an (unvalidated) scene.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Scene> {
    let bytes = crate::read_file(path)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let fallback_name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let binary = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let source = Source { base_dir, options };
    parse(&bytes, binary, &source, &fallback_name).map_err(|message| SceneError::Parse { path: path.to_path_buf(), message })
}

/// Where a glTF file's own references lead.
struct Source<'a> {
    base_dir: &'a Path,
    options: &'a LoadOptions,
}

fn parse(bytes: &[u8], binary: bool, source: &Source, fallback_name: &str) -> Result<Scene, String> {
    let is_glb = bytes.starts_with(b"glTF");
    if binary && !is_glb {
        return Err("not a binary glTF (GLB) file: it does not begin with the 'glTF' magic bytes.".to_string());
    }
    let (json, blob) = if is_glb { container::split_glb(bytes)? } else { (bytes, None) };
    // Deserialized directly: `Gltf::from_slice` would sniff a JSON chunk starting with "glTF"
    // as another GLB and parse its header unchecked.
    let root = gltf::json::deserialize::from_slice(json).map_err(|e| format!("invalid glTF JSON: {e}."))?;
    let document = gltf::Document::from_json_without_validation(root);
    check_document(&document)?;
    if let Some(ext) = document
        .extensions_required()
        .find(|e| !ACCEPTED_REQUIRED_EXTENSIONS.contains(e) && !e.starts_with("KHR_materials_"))
    {
        return Err(format!("the file requires the glTF extension {ext}, which penumbra does not support."));
    }
    container::check_images(&document, source)?;
    let buffers = container::read_buffers(&document, source, blob)?;
    Loader {
        document: &document,
        buffers: &buffers,
        source,
        scene: Scene::default(),
        default_material: None,
        light_order: Vec::new(),
    }
    .run(fallback_name)
}

/// The gltf crate's validation (every index in range, required fields present), which the
/// rest of the loader relies on, except the POSITION `min`/`max` that many exporters omit:
/// penumbra computes its own bounds.
fn check_document(document: &gltf::Document) -> Result<(), String> {
    use gltf::json::validation::{Checked, Validate};
    let root = document.as_json();
    // The gltf-json validation itself indexes the POSITION accessor unchecked.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive.attributes.get(&Checked::Valid(gltf::json::mesh::Semantic::Positions));
            if let Some(index) = position.filter(|i| i.value() >= root.accessors.len()) {
                return Err(format!(
                    "mesh {m} primitive {p}: POSITION refers to accessor {} but the file has {}.",
                    index.value(),
                    root.accessors.len()
                ));
            }
        }
    }
    let mut problems = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        let path = path().to_string();
        let position_bounds =
            path.contains("attributes[\"POSITION\"]") && (path.ends_with(".min") || path.ends_with(".max"));
        if !position_bounds {
            problems.push(format!("{path}: {error}"));
        }
    });
    match problems.len() {
        0 => Ok(()),
        n => Err(format!("invalid glTF document ({n} problems): {}.", problems[..n.min(8)].join("; "))),
    }
}

/// The `penumbra_light_order` a node's extras give, if any.
fn light_order(node: &gltf::Node) -> Option<usize> {
    let value = parse_extras(node.extras(), LIGHT_ORDER_EXTRAS).ok()??;
    value.as_u64().map(|i| i as usize)
}

fn parse_extras(extras: &gltf::json::Extras, key: &str) -> Result<Option<Value>, String> {
    let Some(raw) = extras else { return Ok(None) };
    let value: Value = serde_json::from_str(raw.get()).map_err(|e| format!("unreadable extras: {e}"))?;
    Ok(value.get(key).cloned())
}

fn vec3_field(value: &Value, key: &str) -> Result<Vec3, String> {
    let array = value.get(key).and_then(Value::as_array).filter(|a| a.len() == 3);
    let numbers: Option<Vec<f32>> = array.and_then(|a| a.iter().map(|x| x.as_f64().map(|x| x as f32)).collect());
    numbers.map(|n| Vec3::new(n[0], n[1], n[2])).ok_or_else(|| format!("'{key}' must be an array of 3 numbers"))
}

fn f32_field(value: &Value, key: &str) -> Result<f32, String> {
    value.get(key).and_then(Value::as_f64).map(|x| x as f32).ok_or_else(|| format!("'{key}' must be a number"))
}

/// An analytic area light from node extras, moved from the node's space to world space (the
/// exporter writes identity nodes). Rects transform exactly; disk and sphere radii scale by
/// the cube root of the determinant, exact for uniform scale.
fn analytic_area_light(value: &Value, world: Mat4) -> Result<(AreaShape, Option<String>), String> {
    let name = value.get("name").and_then(Value::as_str).map(str::to_string);
    let linear = Mat3::from_mat4(world);
    let scale = linear.determinant().abs().cbrt();
    let shape = match value.get("shape").and_then(Value::as_str) {
        Some("rect") => {
            let (u, v) = (linear * vec3_field(value, "u_half")?, linear * vec3_field(value, "v_half")?);
            // A mirroring transform reverses u × v; swapping keeps the emitting side.
            let (u_half, v_half) = if linear.determinant() < 0.0 { (v, u) } else { (u, v) };
            AreaShape::Rect { center: world.transform_point3(vec3_field(value, "center")?), u_half, v_half }
        }
        Some("disk") => AreaShape::Disk {
            center: world.transform_point3(vec3_field(value, "center")?),
            normal: (linear.inverse().transpose() * vec3_field(value, "normal")?).normalize_or_zero(),
            radius: f32_field(value, "radius")? * scale,
        },
        Some("sphere") => AreaShape::Sphere {
            center: world.transform_point3(vec3_field(value, "center")?),
            radius: f32_field(value, "radius")? * scale,
        },
        Some("mesh") => AreaShape::Mesh,
        other => return Err(format!("unknown shape {other:?}; expected rect, disk, sphere or mesh")),
    };
    Ok((shape, name))
}

/// Triangles of a primitive's index list in its mode (glTF 2.0 §3.7.2.1); `None` for
/// points and lines.
fn triangulate(mode: Mode, indices: &[u32]) -> Option<Vec<[u32; 3]>> {
    let n = indices.len();
    let v = |i: usize| indices[i];
    Some(match mode {
        Mode::Triangles => indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .map(|i| if i % 2 == 0 { [v(i), v(i + 1), v(i + 2)] } else { [v(i), v(i + 2), v(i + 1)] })
            .collect(),
        Mode::TriangleFan => (0..n.saturating_sub(2)).map(|i| [v(i + 1), v(i + 2), v(0)]).collect(),
        Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip => return None,
    })
}

fn local_transform(node: &gltf::Node) -> Mat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => Mat4::from_scale_rotation_translation(
            scale.into(),
            Quat::from_array(rotation).normalize(),
            translation.into(),
        ),
    }
}

fn node_label(node: &gltf::Node) -> String {
    match node.name() {
        Some(name) => format!("node {} ('{name}')", node.index()),
        None => format!("node {}", node.index()),
    }
}

fn material(m: gltf::Material, textures: &mut textures::Textures) -> Result<Material, String> {
    let [r, g, b, a] = m.pbr_metallic_roughness().base_color_factor();
    let index = m.index().unwrap_or_default();
    let what = match m.name() {
        Some(name) => format!("material {index} ('{name}')"),
        None => format!("material {index}"),
    };
    Ok(Material {
        name: m.name().map_or_else(|| format!("material {index}"), str::to_string),
        base_color: Vec3::new(r, g, b),
        alpha: a,
        base_color_texture: textures.base_color(&m, &what)?,
        alpha_mode: match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask,
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        },
        alpha_cutoff: m.alpha_cutoff().unwrap_or(Material::default().alpha_cutoff),
        emission: Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0),
        double_sided: m.double_sided(),
    })
}

/// One primitive's vertex data in the node's local space.
struct LocalPrimitive {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    lightmap_uvs: Option<Vec<Vec2>>,
    triangles: Vec<[u32; 3]>,
}

struct Loader<'a> {
    document: &'a gltf::Document,
    buffers: &'a [Vec<u8>],
    source: &'a Source<'a>,
    scene: Scene,
    /// Index of the glTF default material in `scene.materials`, once a primitive needs it.
    default_material: Option<usize>,
    /// Per loaded light, its `penumbra_light_order` extras (files penumbra exported).
    light_order: Vec<Option<usize>>,
}

impl Loader<'_> {
    fn run(mut self, fallback_name: &str) -> Result<Scene, String> {
        let document = self.document;
        let mut textures = textures::Textures::new(document, self.buffers, self.source);
        self.scene.materials = document.materials().map(|m| material(m, &mut textures)).collect::<Result<_, _>>()?;
        self.scene.images = textures.into_images();
        textures::warn_ignored_slots(document);
        if document.skins().next().is_some() || document.animations().next().is_some() {
            log::warn!("the glTF file has skins or animations; penumbra loads the static node hierarchy only.");
        }
        let gltf_scene = document.default_scene().or_else(|| document.scenes().next());
        let roots: Vec<gltf::Node> = match &gltf_scene {
            Some(scene) => scene.nodes().collect(),
            None => {
                log::warn!("the glTF file has no scene; loading every root node.");
                let mut is_child = vec![false; document.nodes().len()];
                document.nodes().flat_map(|n| n.children()).for_each(|c| is_child[c.index()] = true);
                document.nodes().filter(|n| !is_child[n.index()]).collect()
            }
        };
        self.traverse(roots)?;
        self.restore_light_order();
        self.scene.name = fallback_name.to_string();
        if let Some(scene) = &gltf_scene {
            if let Some(name) = scene.name() {
                self.scene.name = name.to_string();
            }
            let what = || format!("scene {} extras '{SCENE_EXTRAS}'", scene.index());
            if let Some(extras) = parse_extras(scene.extras(), SCENE_EXTRAS).map_err(|e| format!("{}: {e}.", what()))? {
                if let Some(name) = extras.get("name").and_then(Value::as_str) {
                    self.scene.name = name.to_string();
                }
                if extras.get("ambient").is_some() {
                    self.scene.ambient = vec3_field(&extras, "ambient").map_err(|e| format!("{}: {e}.", what()))?;
                }
            }
        }
        Ok(self.scene)
    }

    /// Depth-first, parents before children, children in order; an explicit stack so deep
    /// hierarchies cannot overflow the call stack.
    fn traverse(&mut self, roots: Vec<gltf::Node<'_>>) -> Result<(), String> {
        let mut visited = vec![false; self.document.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4)> = roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY)).collect();
        while let Some((node, parent)) = stack.pop() {
            if std::mem::replace(&mut visited[node.index()], true) {
                return Err(format!("{} is reached twice; glTF node hierarchies must be trees.", node_label(&node)));
            }
            let world = parent * local_transform(&node);
            if !world.is_finite() {
                return Err(format!("{} has a non-finite transform.", node_label(&node)));
            }
            self.visit(&node, world)?;
            let children: Vec<gltf::Node> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| (c, world)));
        }
        Ok(())
    }

    fn visit(&mut self, node: &gltf::Node, world: Mat4) -> Result<(), String> {
        if let Some(mesh) = node.mesh() {
            let primitive_count = mesh.primitives().len();
            let mut analytic = parse_extras(node.extras(), AREA_LIGHT_EXTRAS)
                .and_then(|extras| extras.map(|e| analytic_area_light(&e, world)).transpose())
                .map_err(|e| format!("{} extras '{AREA_LIGHT_EXTRAS}': {e}.", node_label(node)))?;
            if analytic.is_some() && primitive_count != 1 {
                log::warn!(
                    "{}: area light extras ignored, its mesh has {primitive_count} primitives.",
                    node_label(node)
                );
                analytic = None;
            }
            let base_name =
                node.name().or(mesh.name()).map_or_else(|| format!("mesh {}", mesh.index()), str::to_string);
            // Only a single-primitive mesh can be one exported light.
            let order = if primitive_count == 1 { light_order(node) } else { None };
            for primitive in mesh.primitives() {
                let name =
                    if primitive_count == 1 { base_name.clone() } else { format!("{base_name}.{}", primitive.index()) };
                self.add_primitive(&name, &primitive, world, analytic.clone(), order)?;
            }
        }
        if let Some(light) = node.light() {
            self.add_light(node, &light, world);
        }
        if let Some(camera) = node.camera() {
            self.add_camera(node, &camera, world)?;
        }
        Ok(())
    }

    fn read_primitive(&self, what: &str, primitive: &gltf::Primitive) -> Result<Option<LocalPrimitive>, String> {
        let Some(position_accessor) = primitive.get(&Semantic::Positions) else {
            log::warn!("{what} has no POSITION attribute and is skipped.");
            return Ok(None);
        };
        let buffers = self.buffers;
        let positions: Vec<Vec3> =
            accessor::read_floats::<3>(&position_accessor, buffers, what)?.into_iter().map(Vec3::from).collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            let p = positions[i];
            return Err(format!("{what}: POSITION element {i} is ({}, {}, {}), not finite.", p.x, p.y, p.z));
        }
        let count = positions.len();
        let attribute = |semantic: Semantic, name: &str| -> Result<Option<gltf::Accessor>, String> {
            match primitive.get(&semantic) {
                Some(a) if a.count() != count => Err(format!(
                    "{what}: {name} accessor {} has {} elements but POSITION has {count}.",
                    a.index(),
                    a.count()
                )),
                other => Ok(other),
            }
        };
        let normals = match attribute(Semantic::Normals, "NORMAL")? {
            Some(a) => Some(accessor::read_floats::<3>(&a, buffers, what)?.into_iter().map(Vec3::from).collect()),
            None => None,
        };
        let uvs = match attribute(Semantic::TexCoords(0), "TEXCOORD_0")? {
            Some(a) => Some(accessor::read_floats::<2>(&a, buffers, what)?.into_iter().map(Vec2::from).collect()),
            None => None,
        };
        let lightmap_uvs = match attribute(Semantic::TexCoords(1), "TEXCOORD_1")? {
            Some(a) => Some(accessor::read_floats::<2>(&a, buffers, what)?.into_iter().map(Vec2::from).collect()),
            None => None,
        };
        let indices = match primitive.indices() {
            Some(a) => accessor::read_indices(&a, buffers, what)?,
            None => (0..count as u32).collect(),
        };
        if let Some(bad) = indices.iter().find(|&&i| i as usize >= count) {
            return Err(format!("{what}: index {bad} is out of range for its {count} vertices."));
        }
        let Some(triangles) = triangulate(primitive.mode(), &indices) else {
            log::warn!("{what}: {:?} primitives are skipped; penumbra renders triangles only.", primitive.mode());
            return Ok(None);
        };
        Ok(Some(LocalPrimitive { positions, normals, uvs, lightmap_uvs, triangles }))
    }

    fn add_primitive(
        &mut self,
        name: &str,
        primitive: &gltf::Primitive,
        world: Mat4,
        analytic: Option<(AreaShape, Option<String>)>,
        order: Option<usize>,
    ) -> Result<(), String> {
        let what = format!("mesh '{name}'");
        let Some(local) = self.read_primitive(&what, primitive)? else { return Ok(()) };
        let linear = Mat3::from_mat4(world);
        let normal_from_local = linear.inverse().transpose();
        let mut triangles = local.triangles;
        if linear.determinant() < 0.0 {
            // A mirroring transform turns counter-clockwise into clockwise.
            triangles.iter_mut().for_each(|t| t.swap(1, 2));
        }
        // A singular transform has no inverse transpose: flat normals from the world geometry.
        let ws_normals = match local.normals {
            Some(normals) if linear.determinant() != 0.0 && normal_from_local.is_finite() => {
                normals.into_iter().map(|n| (normal_from_local * n).normalize_or_zero()).collect()
            }
            _ => Vec::new(),
        };
        let material = match primitive.material().index() {
            Some(i) => i,
            None => self.default_material(),
        };
        let mut mesh = Mesh {
            name: name.to_string(),
            ws_positions: local.positions.into_iter().map(|p| world.transform_point3(p)).collect(),
            ws_normals,
            uvs: local.uvs,
            lightmap_uvs: local.lightmap_uvs,
            triangles,
            material,
        };
        if mesh.ws_normals.is_empty() {
            shapes::flat_shade(&mut mesh);
        }
        let mesh_index = self.scene.meshes.len();
        self.scene.meshes.push(mesh);
        let material = &self.scene.materials[material];
        let light_shape = match analytic {
            Some((shape, light_name)) => Some((shape, light_name.unwrap_or_else(|| name.to_string()))),
            None if material.is_emissive() => Some((AreaShape::Mesh, name.to_string())),
            None => None,
        };
        if let Some((shape, light_name)) = light_shape {
            let area =
                AreaLight { shape, radiance: material.emission, two_sided: material.double_sided, mesh: mesh_index };
            self.scene.lights.push(Light { name: light_name, kind: LightKind::Area(area) });
            self.light_order.push(order);
        }
        Ok(())
    }

    /// Puts the lights back in the order penumbra exported them in, when every light says
    /// where it belongs and together they name each place once; otherwise keeps node order.
    fn restore_light_order(&mut self) {
        let count = self.scene.lights.len();
        let order: Option<Vec<usize>> = self.light_order.iter().copied().collect();
        let Some(order) = order else { return };
        let mut seen = vec![false; count];
        if order.iter().any(|&i| i >= count || std::mem::replace(&mut seen[i], true)) {
            return;
        }
        let mut slots: Vec<Option<Light>> = (0..count).map(|_| None).collect();
        for (light, i) in self.scene.lights.drain(..).zip(order) {
            slots[i] = Some(light);
        }
        self.scene.lights = slots.into_iter().flatten().collect();
    }

    /// The glTF default material (white, single-sided, glTF 2.0 §3.9.6), added on first use.
    fn default_material(&mut self) -> usize {
        *self.default_material.get_or_insert_with(|| {
            self.scene.materials.push(Material {
                name: "default".to_string(),
                base_color: Vec3::ONE,
                emission: Vec3::ZERO,
                double_sided: false,
                ..Default::default()
            });
            self.scene.materials.len() - 1
        })
    }

    fn add_light(&mut self, node: &gltf::Node, light: &gltf::khr_lights_punctual::Light, world: Mat4) {
        if light.range().is_some() {
            log::warn!(
                "{}: light range ignored; penumbra lights fall off with the inverse square only.",
                node_label(node)
            );
        }
        let power = Vec3::from(light.color()) * light.intensity();
        let ws_position = world.transform_point3(Vec3::ZERO);
        // glTF lights shine down their node's -Z; validation rejects a collapsed direction.
        let ws_direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let kind = match light.kind() {
            gltf::khr_lights_punctual::Kind::Directional => LightKind::Directional { ws_direction, irradiance: power },
            gltf::khr_lights_punctual::Kind::Point => LightKind::Point { ws_position, intensity: power },
            gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => LightKind::Spot {
                ws_position,
                ws_direction,
                intensity: power,
                inner_cone: inner_cone_angle,
                outer_cone: outer_cone_angle,
            },
        };
        let name = light.name().or(node.name()).map_or_else(|| format!("light {}", light.index()), str::to_string);
        self.scene.lights.push(Light { name, kind });
        self.light_order.push(light_order(node));
    }

    fn add_camera(&mut self, node: &gltf::Node, camera: &gltf::Camera, world: Mat4) -> Result<(), String> {
        use gltf::json::camera::Type;
        use gltf::json::validation::Checked;
        // Read from the JSON: the gltf crate's `projection()` panics when `type` names the
        // projection object that is absent.
        let json = &self.document.as_json().cameras[camera.index()];
        let projection = match (json.type_, &json.perspective, &json.orthographic) {
            (Checked::Valid(Type::Perspective), Some(p), _) => {
                Projection::Perspective { yfov: p.yfov, aspect: p.aspect_ratio, znear: p.znear, zfar: p.zfar }
            }
            (Checked::Valid(Type::Orthographic), _, Some(o)) => {
                Projection::Orthographic { xmag: o.xmag, ymag: o.ymag, znear: o.znear, zfar: o.zfar }
            }
            _ => return Err(format!("camera {} lacks the projection object its type names.", camera.index())),
        };
        // Scale is removed: the view direction (-Z) is kept, +Y is made orthogonal to it.
        let z = world.z_axis.truncate().try_normalize();
        let x = z.and_then(|z| world.y_axis.truncate().cross(z).try_normalize());
        let (Some(z), Some(x)) = (z, x) else {
            return Err(format!("{} has a degenerate transform for its camera.", node_label(node)));
        };
        let world_from_camera =
            Mat4::from_cols(x.extend(0.0), z.cross(x).extend(0.0), z.extend(0.0), world.w_axis.truncate().extend(1.0));
        let name = camera.name().or(node.name()).map_or_else(|| format!("camera {}", camera.index()), str::to_string);
        self.scene.cameras.push(Camera { name, world_from_camera, projection });
        Ok(())
    }
}
