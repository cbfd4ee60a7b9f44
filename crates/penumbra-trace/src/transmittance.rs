//! What a shadow ray is traced against: the BVH, and how each mesh's surface lets light
//! through (issue 25's cut-outs and translucent casters).
//!
//! A shadow segment's transmittance T ∈ [0, 1] is the product, over every surface it crosses,
//! of that surface's [`Scene::transmittance_at`]: 0 for an opaque surface and a cut-out's
//! solid part (alpha ≥ `alphaCutoff`), 1 for a cut-out's hole, 1 − alpha for a translucent
//! surface, alpha being `baseColorFactor` alpha × the texture's alpha at the crossing's
//! texture coordinates, read at level 0 with the sampler's magnification filter
//! (`TextureRef::sample_alpha`). The product runs in [`Bvh::transmittance`]'s order and counts
//! a translucent surface once along the edges between its triangles (the BVH's module
//! documentation). Most surfaces need no lookup: [`Casters`] finds once per mesh whether its
//! factor is 0 everywhere, the same everywhere, or read from its texture, and a scene whose
//! surfaces are all opaque traces its shadow rays with [`Bvh::occluded`], as before
//! transmittance existed: the same answers at the same cost.

use crate::bvh::Bvh;
use crate::reference::TraceError;
use glam::Vec3;
use penumbra_scene::Scene;

/// How a mesh's surface treats a shadow ray that crosses it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Caster {
    /// Blocks everywhere: a hit ends the ray with T = 0, without barycentrics or lookups.
    Opaque,
    /// The same factor everywhere (a cut-out or translucent material without a texture, or
    /// with one whose alpha is uniform).
    Uniform(f32),
    /// The factor follows the texture's alpha: looked up at each crossing.
    Textured,
}

/// Every mesh's [`Caster`], found once per scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Casters {
    per_mesh: Vec<Caster>,
    all_opaque: bool,
}

impl Casters {
    /// Fails where a mesh names a material, or a material a texture image, that the scene
    /// does not have, or a textured mesh's coordinates are fewer than its vertices (lookups
    /// would read past their tables).
    pub fn new(scene: &Scene) -> Result<Casters, TraceError> {
        for (i, material) in scene.materials.iter().enumerate() {
            if let Some(texture) = &material.base_color_texture
                && texture.image >= scene.images.len()
            {
                return Err(TraceError::Invalid(format!("material {i} ('{}') names image {} of {}", material.name, texture.image, scene.images.len())));
            }
        }
        let per_mesh = (scene.meshes.iter().enumerate())
            .map(|(i, mesh)| {
                let material = scene.materials.get(mesh.material).ok_or_else(|| {
                    TraceError::Invalid(format!("mesh {i} ('{}') names material {} of {}", mesh.name, mesh.material, scene.materials.len()))
                })?;
                if let Some(texture) = &material.base_color_texture {
                    let uvs = if texture.tex_coord == 0 { &mesh.uvs } else { &mesh.lightmap_uvs };
                    if uvs.as_ref().is_some_and(|uvs| uvs.len() < mesh.ws_positions.len()) {
                        return Err(TraceError::Invalid(format!("mesh {i} ('{}') has fewer texture coordinates than vertices", mesh.name)));
                    }
                }
                Ok(match material.uniform_transmittance(&scene.images) {
                    Some(t) if t <= 0.0 => Caster::Opaque,
                    Some(t) => Caster::Uniform(t),
                    None => Caster::Textured,
                })
            })
            .collect::<Result<Vec<_>, TraceError>>()?;
        let all_opaque = per_mesh.iter().all(|c| *c == Caster::Opaque);
        Ok(Casters { per_mesh, all_opaque })
    }

    /// Mesh `mesh`'s caster.
    pub fn mesh(&self, mesh: usize) -> Caster {
        self.per_mesh[mesh]
    }

    /// Every surface blocks everywhere: shadow rays take [`Bvh::occluded`].
    pub fn all_opaque(&self) -> bool {
        self.all_opaque
    }
}

/// A scene's BVH with its casters: what shadow rays are traced against.
#[derive(Clone, Copy)]
pub struct Occluders<'a> {
    pub bvh: &'a Bvh,
    pub scene: &'a Scene,
    pub casters: &'a Casters,
}

impl Occluders<'_> {
    /// T along `ws_origin + t · ws_direction`, t in (0, t_max], ignoring mesh `skip_mesh`
    /// (an analytic emitter's own). Cost: one any-hit walk, [`Bvh::occluded`]'s when every
    /// surface is opaque; otherwise a walk that goes on past every surface that lets light
    /// through, with a texture lookup (one texel, or four under linear filtering) per crossing
    /// of a [`Caster::Textured`] mesh.
    #[inline]
    pub fn transmittance(&self, ws_origin: Vec3, ws_direction: Vec3, t_max: f32, skip_mesh: Option<u32>) -> f32 {
        if !self.casters.all_opaque {
            return self.walk(ws_origin, ws_direction, t_max, skip_mesh);
        }
        let blocked = match skip_mesh {
            None => self.bvh.occluded(ws_origin, ws_direction, t_max),
            Some(skip) => self.bvh.occluded_where(ws_origin, ws_direction, t_max, |prim| prim.mesh != skip),
        };
        if blocked { 0.0 } else { 1.0 }
    }

    // Out of line, so that the opaque path above stays small enough to inline into the
    // estimators' sample loops as the plain any-hit call it replaces (callgrind: with the walk
    // inlined too, area-light's estimates ran 2 % more instructions).
    #[inline(never)]
    fn walk(&self, ws_origin: Vec3, ws_direction: Vec3, t_max: f32, skip_mesh: Option<u32>) -> f32 {
        self.bvh.transmittance(ws_origin, ws_direction, t_max, |crossing| {
            let mesh = crossing.prim.mesh;
            if Some(mesh) == skip_mesh {
                return 1.0;
            }
            match self.casters.per_mesh[mesh as usize] {
                Caster::Opaque => 0.0,
                Caster::Uniform(t) => t,
                Caster::Textured => {
                    let b = crossing.barycentrics();
                    self.scene.transmittance_at(mesh as usize, crossing.prim.triangle as usize, b.x, b.y)
                }
            }
        })
    }
}
