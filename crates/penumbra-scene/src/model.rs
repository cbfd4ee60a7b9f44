//! The scene model every other crate reads: world-space triangle meshes, Lambertian materials,
//! lights in radiometric units, cameras.
//!
//! Conventions (stated once, used everywhere):
//! - World space is right-handed, +Y up, metres (glTF's convention).
//! - Mesh vertices are already in world space: node hierarchies are flattened at load time.
//! - Front faces wind counter-clockwise seen from the side their normal points to (glTF).
//! - Radiometric units: point/spot `intensity` is radiant intensity [W/sr], directional
//!   `irradiance` is irradiance on a surface facing the light [W/m²], area-light and emissive
//!   `radiance` is radiance [W/(m²·sr)]. All three are RGB.

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::texture::{AlphaMode, Image, TextureRef};

/// An indexed triangle mesh in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub name: String,
    pub ws_positions: Vec<Vec3>,
    /// One unit normal per vertex (computed from the faces when the source has none).
    pub ws_normals: Vec<Vec3>,
    /// Texture coordinates, when the source has them.
    pub uvs: Option<Vec<Vec2>>,
    /// Light-map coordinates (glTF `TEXCOORD_1`, the convention of three.js, Unity and Godot),
    /// when the source has them.
    pub lightmap_uvs: Option<Vec<Vec2>>,
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

impl Mesh {
    /// Texture coordinate set `set` (0: `uvs`, 1: `lightmap_uvs`) at barycentric (b1, b2) of
    /// triangle `triangle`, (0, 0) where the mesh has no such set (validation drops the
    /// textures of materials whose meshes lack their set, so a scene that has been validated
    /// never asks for one).
    pub fn texcoord(&self, set: u32, triangle: usize, b1: f32, b2: f32) -> Vec2 {
        let uvs = if set == 0 { self.uvs.as_ref() } else { self.lightmap_uvs.as_ref() };
        match uvs {
            Some(uvs) => crate::texture::interpolate(self.triangles[triangle].map(|i| uvs[i as usize]), b1, b2),
            None => Vec2::ZERO,
        }
    }

    /// The box around its vertices.
    pub fn bounds(&self) -> Bounds {
        let mut b = Bounds::EMPTY;
        self.ws_positions.iter().for_each(|&p| b.grow(p));
        b
    }

    /// The area-weighted centroid of the triangles (the first vertex when they have no area).
    pub fn area_weighted_centroid(&self) -> Vec3 {
        let (mut weighted, mut total) = (Vec3::ZERO, 0.0);
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.ws_positions[i as usize]);
            let area = 0.5 * (b - a).cross(c - a).length();
            weighted += area * (a + b + c) / 3.0;
            total += area;
        }
        if total > 0.0 { weighted / total } else { self.ws_positions.first().copied().unwrap_or(Vec3::ZERO) }
    }
}

/// A Lambertian, optionally emissive material, opaque, cut out or translucent.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Diffuse reflectance ρ in 0..=1 per channel (glTF `baseColorFactor` rgb), multiplied by
    /// the texture's where it has one.
    pub base_color: Vec3,
    /// glTF `baseColorFactor` alpha, multiplied by the texture's alpha.
    pub alpha: f32,
    /// glTF `baseColorTexture`: its rgb multiplies `base_color`, its alpha `alpha`.
    pub base_color_texture: Option<TextureRef>,
    /// glTF `alphaMode`: how alpha turns into coverage and transmittance.
    pub alpha_mode: AlphaMode,
    /// glTF `alphaCutoff` (0.5 by default): a `Mask` surface is there where alpha ≥ it.
    pub alpha_cutoff: f32,
    /// Emitted radiance [W/(m²·sr)]: glTF `emissiveFactor` × `KHR_materials_emissive_strength`.
    pub emission: Vec3,
    /// glTF `doubleSided`: back faces are rendered (with flipped normals) and an emissive
    /// surface emits from both sides.
    pub double_sided: bool,
}

/// glTF's default material (§3.9.6): white, opaque, single-sided, not emissive.
impl Default for Material {
    fn default() -> Self {
        Material {
            name: String::new(),
            base_color: Vec3::ONE,
            alpha: 1.0,
            base_color_texture: None,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            emission: Vec3::ZERO,
            double_sided: false,
        }
    }
}

impl Material {
    /// An opaque Lambertian material of reflectance `base_color`.
    pub fn diffuse(name: &str, base_color: Vec3) -> Material {
        Material { name: name.to_string(), base_color, ..Material::default() }
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// The transmittance when it is the same everywhere on the surface (always for `Opaque`,
    /// and for the other modes without a texture or with one of uniform alpha); `None` when
    /// it varies with the texture coordinates.
    pub fn uniform_transmittance(&self, images: &[Image]) -> Option<f32> {
        if self.alpha_mode == AlphaMode::Opaque {
            return Some(0.0);
        }
        let texture_alpha = match &self.base_color_texture {
            None => 1.0,
            Some(t) => images[t.image].uniform_alpha? as f32 / 255.0,
        };
        Some(crate::texture::transmittance(self.alpha_mode, self.alpha * texture_alpha, self.alpha_cutoff))
    }

    /// Whether the surface blocks all light everywhere: a shadow ray that meets it stops.
    pub fn is_opaque(&self, images: &[Image]) -> bool {
        self.uniform_transmittance(images) == Some(0.0)
    }

    /// What the surface is to a ray, camera or shadow: every pass that draws or traces the
    /// scene sorts its materials by this.
    pub fn coverage(&self, images: &[Image]) -> Coverage {
        match self.uniform_transmittance(images) {
            Some(0.0) => Coverage::Opaque,
            Some(1.0) => Coverage::Invisible,
            _ if self.alpha_mode == AlphaMode::Mask => Coverage::Cutout,
            _ => Coverage::Translucent,
        }
    }
}

/// A material's [`Material::coverage`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Coverage {
    /// Blocks everywhere (`Opaque`, and a `Mask` or `Blend` whose alpha is 1 everywhere).
    Opaque,
    /// A `Mask` whose texture has holes: there or not, texel by texel.
    Cutout,
    /// A `Blend` surface that lets 1 − alpha through somewhere (uniform or textured alpha).
    Translucent,
    /// Lets everything through everywhere (a `Mask` below its cutoff, a `Blend` of alpha 0):
    /// nothing draws or casts it.
    Invisible,
}

/// The analytic shape of an area light. Every area light also has a mesh (its visible,
/// emissive geometry): exact for rectangles and meshes, a tessellation for disks and spheres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaShape {
    /// A parallelogram `center ± u_half ± v_half`; it emits toward `u_half × v_half`.
    Rect { center: Vec3, u_half: Vec3, v_half: Vec3 },
    /// A disk of `radius` around `center`, emitting toward `normal` (unit).
    Disk { center: Vec3, normal: Vec3, radius: f32 },
    /// A sphere, emitting outward.
    Sphere { center: Vec3, radius: f32 },
    /// The light is its mesh: every triangle of [`AreaLight::mesh`] is a polygonal emitter.
    Mesh,
}

#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    pub shape: AreaShape,
    /// Emitted radiance [W/(m²·sr)], uniform over the surface.
    pub radiance: Vec3,
    /// Emits from both sides (ignored for spheres).
    pub two_sided: bool,
    /// Index into [`Scene::meshes`] of the light's visible emissive geometry.
    pub mesh: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// Light arriving along `ws_direction` (unit, the direction the light travels).
    Directional { ws_direction: Vec3, irradiance: Vec3 },
    Point { ws_position: Vec3, intensity: Vec3 },
    /// glTF spot: full intensity inside `inner_cone`, smooth falloff to zero at `outer_cone`
    /// (half-angles in radians, measured from `ws_direction`, the unit axis of the cone).
    Spot { ws_position: Vec3, ws_direction: Vec3, intensity: Vec3, inner_cone: f32, outer_cone: f32 },
    Area(AreaLight),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub name: String,
    pub kind: LightKind,
}

impl Light {
    /// Punctual lights (point, spot, directional) cast hard shadows: S_l ∈ {0, 1}.
    pub fn is_punctual(&self) -> bool {
        !matches!(self.kind, LightKind::Area(_))
    }

    /// The point a hard-shadow technique casts this light from, homogeneous: (position, 1) for
    /// point and spot lights, (−direction, 0) at infinity for directional ones, and for area
    /// lights their centre (a mesh emitter's area-weighted centroid), where they stand in as a
    /// point light: hard shadows, not soft.
    pub fn ws_hard_shadow_point(&self, scene: &Scene) -> Vec4 {
        match &self.kind {
            LightKind::Directional { ws_direction, .. } => (-*ws_direction).extend(0.0),
            LightKind::Point { ws_position, .. } | LightKind::Spot { ws_position, .. } => ws_position.extend(1.0),
            LightKind::Area(area) => match area.shape {
                AreaShape::Rect { center, .. } | AreaShape::Disk { center, .. } | AreaShape::Sphere { center, .. } => center.extend(1.0),
                AreaShape::Mesh => scene.meshes[area.mesh].area_weighted_centroid().extend(1.0),
            },
        }
    }

    /// An area light's emitter mesh, which casts nothing onto what its own light reaches.
    pub fn emitter_mesh(&self) -> Option<usize> {
        match &self.kind {
            LightKind::Area(area) => Some(area.mesh),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// `yfov` is the full vertical field of view in radians. `aspect` (width / height) is the
    /// camera's own, when it has one; renders otherwise take it from the image size.
    Perspective { yfov: f32, aspect: Option<f32>, znear: f32, zfar: Option<f32> },
    /// `xmag`, `ymag` are half the width and height of the view volume (glTF).
    Orthographic { xmag: f32, ymag: f32, znear: f32, zfar: f32 },
}

/// A camera looking down its local -Z with +Y up (glTF).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: String,
    /// Rigid transform (rotation + translation) from camera space to world space.
    pub world_from_camera: Mat4,
    pub projection: Projection,
}

impl Camera {
    pub fn look_at(name: &str, ws_eye: Vec3, ws_target: Vec3, ws_up: Vec3, projection: Projection) -> Self {
        let camera_from_world = Mat4::look_at_rh(ws_eye, ws_target, ws_up);
        Camera { name: name.to_string(), world_from_camera: camera_from_world.inverse(), projection }
    }

    pub fn ws_position(&self) -> Vec3 {
        self.world_from_camera.w_axis.truncate()
    }

    /// The projection every renderer in penumbra uses, for an image of `aspect` = width /
    /// height: wgpu clip space (x, y in [-1, 1], +y up) with reversed-Z depth (1 at the near
    /// plane, 0 at the far plane, or at infinity when the camera has none), which spreads float
    /// depth precision evenly over distance. The vertical extent (yfov, ymag) is kept and the
    /// horizontal one follows the aspect, so pixels stay square.
    pub fn clip_from_camera(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective { yfov, znear, zfar: None, .. } => Mat4::perspective_infinite_reverse_rh(yfov, aspect, znear),
            // glam's finite perspective with near and far swapped is the reversed-Z projection.
            Projection::Perspective { yfov, znear, zfar: Some(zfar), .. } => Mat4::perspective_rh(yfov, aspect, zfar, znear),
            Projection::Orthographic { ymag, znear, zfar, .. } => {
                Mat4::orthographic_rh(-ymag * aspect, ymag * aspect, -ymag, ymag, zfar, znear)
            }
        }
    }
}

/// Axis-aligned bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    pub const EMPTY: Bounds = Bounds { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }
}

/// A whole scene. Built by the loaders and by [`crate::builtin`]; checked by [`Scene::validate`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Scene {
    pub name: String,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub cameras: Vec<Camera>,
    /// Constant ambient radiance added to every surface as ρ · ambient (0 unless asked for).
    pub ambient: Vec3,
    /// The decoded images materials' textures refer to ([`TextureRef::image`]).
    pub images: Vec<Image>,
}

impl Scene {
    /// Makes every material `OPAQUE` (alpha 1), keeping its colour and texture: the same
    /// geometry with no cut-outs and no translucent casters, which `--opaque` renders to show
    /// what they cost a technique (or change its image).
    pub fn make_opaque(&mut self) {
        for material in &mut self.materials {
            (material.alpha_mode, material.alpha) = (crate::texture::AlphaMode::Opaque, 1.0);
        }
    }

    pub fn bounds(&self) -> Bounds {
        let mut b = Bounds::EMPTY;
        for m in &self.meshes {
            for &p in &m.ws_positions {
                b.grow(p);
            }
        }
        b
    }

    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles.len()).sum()
    }

    /// Alpha (factor × texture) at barycentric (b1, b2) of triangle `triangle` of mesh `mesh`.
    pub fn alpha_at(&self, mesh: usize, triangle: usize, b1: f32, b2: f32) -> f32 {
        let mesh = &self.meshes[mesh];
        let material = &self.materials[mesh.material];
        match &material.base_color_texture {
            None => material.alpha,
            Some(texture) => material.alpha * texture.sample_alpha(&self.images, mesh.texcoord(texture.tex_coord, triangle, b1, b2)),
        }
    }

    /// The factor a shadow ray crossing triangle `triangle` of mesh `mesh` at barycentric
    /// (b1, b2) multiplies S_l by: 0 for an opaque surface and a cut-out's solid part, 1 for
    /// a cut-out's hole, 1 − alpha for a translucent surface.
    pub fn transmittance_at(&self, mesh: usize, triangle: usize, b1: f32, b2: f32) -> f32 {
        let material = &self.materials[self.meshes[mesh].material];
        match material.uniform_transmittance(&self.images) {
            Some(t) => t,
            None => crate::texture::transmittance(material.alpha_mode, self.alpha_at(mesh, triangle, b1, b2), material.alpha_cutoff),
        }
    }

    /// The diffuse reflectance ρ (factor × texture, linear RGB) at barycentric (b1, b2) of a
    /// triangle, read as every CPU lookup is (level 0, the magnification filter).
    pub fn base_color_at(&self, mesh: usize, triangle: usize, b1: f32, b2: f32) -> Vec3 {
        let mesh = &self.meshes[mesh];
        let material = &self.materials[mesh.material];
        match &material.base_color_texture {
            None => material.base_color,
            Some(texture) => material.base_color * texture.sample(&self.images, mesh.texcoord(texture.tex_coord, triangle, b1, b2)).truncate(),
        }
    }

    /// Checks and repairs the scene; see [`crate::validate::validate`].
    pub fn validate(self) -> crate::Result<Scene> {
        crate::validate::validate(self)
    }
}
