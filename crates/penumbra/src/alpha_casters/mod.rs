//! What the geometric techniques (shadow_volume, area_subdivision, planar_projection,
//! projective_texture) make of a material's alpha as a caster, decided once per technique: what
//! each mesh casts ([`Cast`]), the cut-outs' solid parts as polygons ([`cut_out`], solid.rs and
//! texel_grid.rs), the blend that multiplies translucent shadows into S_l ([`MULTIPLY`]), and the
//! one warning per material a technique gives where it cannot honour it.
//!
//! The truth they follow is the reference's: a shadow ray multiplies the transmittances of every
//! surface it crosses (0 for opaque surfaces and a cut-out's solid texels, 1 for its holes,
//! 1 − alpha for translucent ones), alpha read at level 0 with the magnification filter.

pub mod solid;
pub mod texel_grid;

use crate::params::{ParamDesc, ParamKind};
use penumbra_gpu::{GpuContext, wgpu};
use penumbra_scene::{Coverage, Scene};
pub use solid::SolidMesh;

/// What one mesh casts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cast {
    /// Nothing: its material lets all light through (a cut-out below its cutoff, alpha 0).
    Nothing,
    Opaque,
    /// A cut-out with holes: solid texels block, holes let all through.
    Cutout,
    /// Lets this fraction through everywhere (uniform alpha, or a technique's stand-in).
    Translucent(f32),
    /// Lets 1 − alpha through, alpha varying over its texture: for techniques that read the
    /// texture where the shadow falls.
    TexturedTranslucent,
}

impl Cast {
    pub fn is_translucent(self) -> bool {
        matches!(self, Cast::Translucent(_) | Cast::TexturedTranslucent)
    }
}

/// What a technique can do with translucent casters.
#[derive(Clone, Copy, Debug)]
pub struct Abilities {
    /// It reads a translucent caster's texture per fragment; without, a textured translucent
    /// caster lets its mean transmittance through.
    pub textured_translucency: bool,
    /// The device blends into R32Float (FLOAT32_BLENDABLE), which multiplying translucent
    /// shadows into S_l needs; without, translucent casters cast opaque shadows.
    pub blending: bool,
}

/// Translucent shadows multiply S_l by their transmittance: destination × source.
pub const MULTIPLY: wgpu::BlendState = {
    let times_source = wgpu::BlendComponent { src_factor: wgpu::BlendFactor::Zero, dst_factor: wgpu::BlendFactor::Src, operation: wgpu::BlendOperation::Add };
    wgpu::BlendState { color: times_source, alpha: times_source }
};

/// Whether `gpu` can apply [`MULTIPLY`] to S_l's R32Float.
pub fn can_multiply(gpu: &GpuContext) -> bool {
    gpu.device.features().contains(wgpu::Features::FLOAT32_BLENDABLE)
}

/// `cutout_triangles`' default, for callers without parameters (`scene export --shadows`).
pub const DEFAULT_CUTOUT_TRIANGLES: usize = 2_000_000;

/// The parameter of the techniques that cut cut-outs into polygons (its default is
/// [`DEFAULT_CUTOUT_TRIANGLES`], which a test keeps equal).
pub const CUTOUT_TRIANGLES: ParamDesc = ParamDesc {
    key: "cutout_triangles",
    kind: ParamKind::Int { min: 0, max: 1 << 28 },
    default: "2000000",
    doc: "most triangles (and pieces of solid texels before they are joined) the cut-out casters' solid polygons may \
          take, all cut-outs together; a cut-out past it, or whose triangles cover more than 64 times as many texels, \
          casts as opaque with a warning",
};

/// Whether some material of `scene` is a cut-out (the techniques' `applies` for
/// `cutout_triangles`).
pub fn has_cutouts(scene: &Scene) -> bool {
    scene.materials.iter().any(|m| m.coverage(&scene.images) == Coverage::Cutout)
}

/// The mean transmittance of a translucent material over its texture's texels.
fn mean_transmittance(scene: &Scene, material: &penumbra_scene::Material) -> f32 {
    let Some(texture) = &material.base_color_texture else { return 1.0 - material.alpha };
    let image = &scene.images[texture.image];
    let sum: f64 = image.rgba8.chunks_exact(4).map(|t| t[3] as f64 / 255.0).sum();
    let mean_alpha = sum / (image.width as f64 * image.height as f64);
    (1.0 - material.alpha as f64 * mean_alpha).clamp(0.0, 1.0) as f32
}

/// Per mesh of `scene`, what it casts for `technique`, with one warning per material the
/// technique cannot honour, naming it and what it casts instead.
pub fn mesh_casts(scene: &Scene, technique: &str, abilities: Abilities) -> Vec<Cast> {
    let per_material: Vec<Cast> = scene
        .materials
        .iter()
        .map(|material| {
            let cast = match material.coverage(&scene.images) {
                Coverage::Opaque => Cast::Opaque,
                Coverage::Invisible => Cast::Nothing,
                Coverage::Cutout => Cast::Cutout,
                Coverage::Translucent => match material.uniform_transmittance(&scene.images) {
                    Some(t) => Cast::Translucent(t),
                    None if abilities.textured_translucency => Cast::TexturedTranslucent,
                    None => {
                        let t = mean_transmittance(scene, material);
                        log::warn!(
                            "{technique}: translucent material '{}' has an alpha that varies over its texture, which {technique}'s \
                             geometry cannot follow; its shadow lets its mean transmittance {t:.3} through everywhere",
                            material.name
                        );
                        Cast::Translucent(t)
                    }
                },
            };
            if cast.is_translucent() && !abilities.blending {
                log::warn!(
                    "{technique}: this device cannot blend into 32-bit float targets (FLOAT32_BLENDABLE), which multiplying \
                     translucent shadows needs; translucent material '{}' casts an opaque shadow",
                    material.name
                );
                return Cast::Opaque;
            }
            cast
        })
        .collect();
    scene.meshes.iter().map(|mesh| per_material[mesh.material]).collect()
}

/// The solid polygons of every `Cutout` mesh (`None` for the others), within `budget`
/// triangles in all; a cut-out past the budget is named in a warning and cast opaque
/// (`casts[m]` becomes `Opaque`). Logged per mesh at info level.
pub fn cut_out(scene: &Scene, technique: &str, casts: &mut [Cast], budget: usize) -> Vec<Option<SolidMesh>> {
    let mut left = budget;
    (0..scene.meshes.len())
        .map(|m| {
            if casts[m] != Cast::Cutout {
                return None;
            }
            let (mesh, start) = (&scene.meshes[m], std::time::Instant::now());
            let material = &scene.materials[mesh.material].name;
            match solid::solid_mesh(scene, m, left) {
                Ok(solid) => {
                    left -= solid.triangles.len().min(left);
                    let s = solid.stats;
                    log::info!(
                        "{technique}: cut-out '{}' (material '{material}'): {} triangles → {} of its solid texels ({} whole, {} cut, \
                         {} in holes{}), {:.1} ms",
                        mesh.name,
                        mesh.triangles.len(),
                        solid.triangles.len(),
                        s.whole,
                        s.cut,
                        s.empty,
                        if s.failed > 0 { format!(", {} kept whole where the polygon overlay failed", s.failed) } else { String::new() },
                        start.elapsed().as_secs_f64() * 1e3
                    );
                    Some(solid)
                }
                Err(exceeded) => {
                    let why = match exceeded {
                        solid::Exceeded::Texels(n) => format!("its triangles cover {n} texels, more than 64 × cutout_triangles={budget}"),
                        solid::Exceeded::Triangles => format!("its solid texels need more polygons than cutout_triangles={budget} allows"),
                    };
                    log::warn!(
                        "{technique}: cut-out mesh '{}' (material '{material}'): {why} (less what the cut-outs before it took); it casts \
                         an opaque shadow of its whole triangles",
                        mesh.name
                    );
                    casts[m] = Cast::Opaque;
                    None
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests;
