//! What casts volumes, decided once when the technique is built: every mesh whose material
//! blocks light somewhere, cut-outs as the polygons of their solid texels (so their volumes
//! are exact), translucent meshes in *volume sets* of equal transmittance, each counted in
//! the stencil apart from the others (Kim, Baek, Lee & Lee 2008): S_l is the opaque set's
//! test times t^n for each translucent set, n its count at the surface.
//!
//! A translucent caster is always cast two-sided (every face, light-averted ones reversed), so
//! its count is the number of its surfaces between the light and the point, as many factors as
//! the reference's shadow ray multiplies (two for a closed glass ball, not one).

use super::adjacency::CasterMesh;
use super::near_clip;
use super::silhouette::{CasterFlags, Extrusion};
use super::Mode;
use crate::alpha_casters::{self, Abilities, Cast};
use crate::frame::View;
use glam::Vec3;
use penumbra_scene::Scene;
use std::borrow::Cow;
use std::ops::Range;

/// One caster: a mesh's triangles, or a cut-out's solid polygons.
pub struct Caster<'a> {
    /// The scene mesh it comes from.
    pub mesh: usize,
    /// Its vertex positions: the mesh's own, or its solid polygons' (which begin with them).
    pub ws_positions: Cow<'a, [Vec3]>,
    pub geometry: CasterMesh,
    /// 0 for an opaque caster.
    pub transmittance: f32,
}

impl Caster<'_> {
    /// Cast with edge multiplicities, light-averted faces reversed: not a closed 2-manifold, or
    /// translucent (its count is then its surfaces crossed).
    pub fn two_sided(&self) -> bool {
        !self.geometry.is_closed_manifold() || self.transmittance > 0.0
    }
}

/// Casters counted in one stencil pass: the opaque ones (set 0, transmittance 0), then one set
/// per transmittance of the translucent ones.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeSet {
    /// Their range in the caster list.
    pub casters: Range<usize>,
    pub transmittance: f32,
}

/// Every caster of `scene` in set order, the sets, and the milliseconds the cut-outs' polygons
/// took (when there are cut-outs). Meshes that are not closed (a ground plane, the usual case,
/// and every cut-out) are cast two-sided with edge multiplicities, which keeps their shadows
/// exact, so they are named once, at info level.
pub fn casters<'a>(scene: &'a Scene, technique: &str, blending: bool, cutout_budget: usize) -> (Vec<Caster<'a>>, Vec<VolumeSet>, Option<f64>) {
    let (casters, cutout_ms) = caster_meshes(scene, technique, blending, cutout_budget);
    let mut sets = vec![VolumeSet { casters: 0..0, transmittance: 0.0 }];
    for (i, c) in casters.iter().enumerate() {
        let last = sets.last_mut().expect("the opaque set");
        if c.transmittance == last.transmittance {
            last.casters.end = i + 1;
        } else {
            sets.push(VolumeSet { casters: i..i + 1, transmittance: c.transmittance });
        }
    }
    let open: Vec<String> = casters
        .iter()
        .filter(|c| !c.geometry.is_closed_manifold())
        .map(|c| format!("'{}' ({} open, {} non-manifold edges)", scene.meshes[c.mesh].name, c.geometry.open_edges, c.geometry.non_manifold_edges))
        .collect();
    if !open.is_empty() {
        log::info!("{technique}: not closed 2-manifolds, cast two-sided with edge multiplicities: {}", open.join(", "));
    }
    if sets.len() > 1 {
        log::info!(
            "{technique}: {} translucent volume sets (transmittance {}), each counted in a stencil pass of its own",
            sets.len() - 1,
            sets[1..].iter().map(|s| format!("{:.3}", s.transmittance)).collect::<Vec<_>>().join(", ")
        );
    }
    (casters, sets, cutout_ms)
}

/// Every mesh of `scene` that casts, with its edge table (a cut-out's solid texels' polygons in
/// its place), opaque first and then by transmittance (stable: each keeps the scene's order),
/// and the milliseconds the cut-outs' polygons took (when there are cut-outs). Also the
/// silhouettes penumbra_map casts from.
pub fn caster_meshes<'a>(scene: &'a Scene, technique: &str, blending: bool, cutout_budget: usize) -> (Vec<Caster<'a>>, Option<f64>) {
    let mut casts = alpha_casters::mesh_casts(scene, technique, Abilities { textured_translucency: false, blending });
    let start = std::time::Instant::now();
    let solids = alpha_casters::cut_out(scene, technique, &mut casts, cutout_budget);
    let cutout_ms = solids.iter().any(Option::is_some).then(|| start.elapsed().as_secs_f64() * 1e3);
    let mut casters: Vec<Caster<'a>> = Vec::new();
    for ((m, mesh), solid) in scene.meshes.iter().enumerate().zip(solids) {
        let transmittance = match casts[m] {
            Cast::Nothing => continue,
            Cast::Opaque | Cast::Cutout => 0.0,
            Cast::Translucent(t) => t,
            Cast::TexturedTranslucent => unreachable!("mesh_casts gives it only to techniques that read textures"),
        };
        let (ws_positions, geometry) = match solid {
            Some(solid) => {
                let geometry = CasterMesh::new(&solid.ws_positions, &solid.triangles);
                (Cow::Owned(solid.ws_positions), geometry)
            }
            None => (Cow::Borrowed(mesh.ws_positions.as_slice()), CasterMesh::new(&mesh.ws_positions, &mesh.triangles)),
        };
        casters.push(Caster { mesh: m, ws_positions, geometry, transmittance });
    }
    casters.sort_by(|a, b| a.transmittance.total_cmp(&b.transmittance));
    (casters, cutout_ms)
}

/// One light: how its volumes are extruded and what each caster does for it.
pub struct VolumeLight {
    pub extrusion: Extrusion,
    pub flags: Vec<CasterFlags>,
}

/// Per light, its extrusion and what each caster does. `mode=auto` decides here, once: a
/// renderer's camera does not move.
pub fn volume_lights(scene: &Scene, casters: &[Caster<'_>], view: &View, mode: Mode) -> Vec<VolumeLight> {
    let near = near_clip::ws_near_rectangle(view.clip_from_world);
    let bounds = scene.bounds();
    scene
        .lights
        .iter()
        .map(|light| {
            let (ws_light, own_mesh) = (light.ws_hard_shadow_point(scene), light.emitter_mesh());
            if own_mesh.is_some() {
                log::warn!("shadow_volume: area light '{}' is taken as a point at its centre (hard shadows)", light.name);
            }
            let flags: Vec<CasterFlags> = casters
                .iter()
                .map(|c| CasterFlags {
                    zfail: match mode {
                        Mode::Zpass => false,
                        Mode::Zfail => true,
                        Mode::Auto => near_clip::may_cut_near_plane(&near, ws_light, c.geometry.ws_center, c.geometry.ws_half_extent),
                    },
                    two_sided: c.two_sided(),
                    casts: own_mesh != Some(c.mesh),
                })
                .collect();
            if mode == Mode::Auto {
                let zfail: Vec<&str> = flags.iter().zip(casters).filter(|(f, _)| f.zfail).map(|(_, c)| scene.meshes[c.mesh].name.as_str()).collect();
                log::info!("shadow_volume: light '{}': z-fail for [{}], z-pass for the other casters", light.name, zfail.join(", "));
            }
            let extrusion = if view.perspective {
                Extrusion { ws_light, far_epsilon: 0.0 }
            } else {
                let vertices = casters.iter().flat_map(|c| c.ws_positions.iter().copied());
                Extrusion::finite(ws_light, vertices, bounds.min, bounds.max)
            };
            VolumeLight { extrusion, flags }
        })
        .collect()
}
