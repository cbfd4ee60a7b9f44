//! `penumbra scene export --shadows`: the scene with every mesh split into its lit and its
//! shadowed part under one light, as geometry any glTF viewer shows.

use super::{Casters, Coverage, subdivide_light};
use crate::{Error, alpha_casters};
use glam::{DVec3, Vec3};

/// A triangle's corners: world positions with their normals.
type Corners = [(DVec3, DVec3); 3];

/// The scene with every mesh split by light `light`'s shadow (`penumbra scene export
/// --shadows`): each mesh becomes `<name> lit` and `<name> shadowed` (empty parts left out; the
/// shadowed part in a copy of its material at a quarter of the albedo, so any glTF viewer shows
/// the exact shadow geometry), normals interpolated from the triangle each part lies on. An
/// area light's emitter mesh stays whole, so the light keeps its mesh, as do invisible meshes,
/// which receive nothing; translucent shadows are left out (with a warning).
/// CPU only.
pub fn shadow_scene(scene: &penumbra_scene::Scene, light: usize) -> Result<penumbra_scene::Scene, Error> {
    use penumbra_scene::{LightKind, Material, Mesh};
    if light >= scene.lights.len() {
        return Err(Error::Invalid(format!("light {light} of a scene with {} lights", scene.lights.len())));
    }
    let casters = Casters::new(scene, true, alpha_casters::DEFAULT_CUTOUT_TRIANGLES)?;
    let (receivers, stats) = subdivide_light(scene, &casters, light)?;
    log::info!("area_subdivision: {} receivers split into {} polygons ({} failed)", stats.split, stats.polygons, stats.failed);
    if stats.translucent_triangles > 0 {
        log::warn!(
            "scene export --shadows: the translucent casters' shadows ({} triangles) are not in the export, which splits each mesh into its lit and its (opaquely) shadowed part",
            stats.translucent_triangles
        );
    }
    // Per mesh, its lit and shadowed triangles.
    let mut parts: Vec<[Vec<Corners>; 2]> = vec![[Vec::new(), Vec::new()]; scene.meshes.len()];
    let mesh_extent: Vec<f32> = (scene.meshes.iter())
        .map(|m| {
            let (lo, hi) = m.ws_positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            (hi - lo).length_squared()
        })
        .collect();
    for r in &receivers {
        let mesh = &scene.meshes[r.prim.mesh as usize];
        let corners = mesh.triangles[r.prim.triangle as usize];
        let normals = corners.map(|i| mesh.ws_normals[i as usize].as_dvec3());
        let [a, b, c] = r.triangle;
        let cross = (b - a).cross(c - a);
        let normal_at = |p: DVec3| {
            // Barycentrics of p in (a, b, c) from sub-triangle areas.
            let area = cross.length_squared();
            if area == 0.0 {
                return normals[0];
            }
            let wb = (p - a).cross(c - a).dot(cross) / area;
            let wc = (b - a).cross(p - a).dot(cross) / area;
            (normals[0] * (1.0 - wb - wc) + normals[1] * wb + normals[2] * wc).normalize_or_zero()
        };
        let with_normals = |t: &[DVec3; 3]| t.map(|p| (p, normal_at(p)));
        let (lit, shadowed): (Vec<[DVec3; 3]>, Vec<[DVec3; 3]>) = match &r.coverage {
            Coverage::Lit => (vec![r.triangle], Vec::new()),
            Coverage::Shadowed => (Vec::new(), vec![r.triangle]),
            Coverage::Split { lit, shadowed, .. } => (lit.clone(), shadowed.clone()),
        };
        // Keep the receiver's winding, so the parts face where it faced.
        let wind = |t: [DVec3; 3]| if (t[1] - t[0]).cross(t[2] - t[0]).dot(cross) < 0.0 { [t[0], t[2], t[1]] } else { t };
        // The triangulation's slivers (collinear points it keeps) have next to no area: drop
        // them as validation would (its threshold against the whole mesh's size).
        let min_double_area = penumbra_scene::validate::DEGENERATE_AREA_FRACTION * mesh_extent[r.prim.mesh as usize];
        let has_area = |t: &[DVec3; 3]| {
            let [p, q, r] = t.map(|v| v.as_vec3());
            (q - p).cross(r - p).length() > min_double_area
        };
        let (lit, shadowed): (Vec<_>, Vec<_>) = (lit.into_iter().filter(has_area).collect(), shadowed.into_iter().filter(has_area).collect());
        let slot = &mut parts[r.prim.mesh as usize];
        slot[0].extend(lit.into_iter().map(wind).map(|t| with_normals(&t)));
        slot[1].extend(shadowed.into_iter().map(wind).map(|t| with_normals(&t)));
    }
    let emitters: Vec<usize> = scene.lights.iter().filter_map(|l| l.emitter_mesh()).collect();
    let mut out = penumbra_scene::Scene { meshes: Vec::new(), materials: scene.materials.clone(), ..scene.clone() };
    let mut shadowed_material = vec![None; scene.materials.len()];
    let mut new_index = vec![0; scene.meshes.len()];
    for (m, mesh) in scene.meshes.iter().enumerate() {
        if emitters.contains(&m) || !casters.receives[m] {
            new_index[m] = out.meshes.len();
            out.meshes.push(mesh.clone());
            continue;
        }
        for (part, triangles) in parts[m].iter().enumerate() {
            if triangles.is_empty() {
                continue;
            }
            let material = if part == 0 {
                mesh.material
            } else {
                *shadowed_material[mesh.material].get_or_insert_with(|| {
                    let base = &scene.materials[mesh.material];
                    out.materials.push(Material { name: format!("{} (shadowed)", base.name), base_color: base.base_color * 0.25, ..base.clone() });
                    out.materials.len() - 1
                })
            };
            let ws_positions = triangles.iter().flatten().map(|(p, _)| p.as_vec3()).collect();
            let ws_normals = triangles.iter().flatten().map(|(_, n)| n.as_vec3()).collect();
            let indices = (0..triangles.len() as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
            let name = format!("{} {}", mesh.name, if part == 0 { "lit" } else { "shadowed" });
            out.meshes.push(Mesh { name, ws_positions, ws_normals, uvs: None, lightmap_uvs: None, triangles: indices, material });
        }
    }
    for l in &mut out.lights {
        if let LightKind::Area(area) = &mut l.kind {
            area.mesh = new_index[area.mesh];
        }
    }
    Ok(penumbra_scene::validate::validate(out)?)
}
