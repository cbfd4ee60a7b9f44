//! Caster tessellation for dual-paraboloid maps. The paraboloid maps a straight edge to an arc
//! of a circle (it is a stereographic projection, which maps great circles to circles), but
//! the rasterizer draws the edge straight between its projected ends: big triangles come out
//! with wrong outlines, the known weakness of DPSM (Brabec et al. 02). Splitting every edge
//! until it subtends a small angle from the light bounds that error below a texel.
//!
//! Cost: on the CPU once per paraboloid light, and a caster pass over the split triangles
//! (a few × 10⁴ for the built-in scenes, never more than `MAX_TRIANGLES`).

use glam::{Vec2, Vec3, Vec4};
use std::collections::HashMap;
use std::ops::Range;

/// Past this count triangles are no longer split (4 M triangles: 48 MB of indices and at most
/// about as much again of positions); a scene that reaches it keeps some straight edges.
pub const MAX_TRIANGLES: usize = 4 << 20;

/// How far, in texels, a split edge's straight image may stray from the true arc.
const CHORD_TEXELS: f32 = 0.05;

/// The largest angle an edge may subtend from the light. Its image is an arc of radius R ≥ 1
/// (the rim circle, in the paraboloid's unscaled units) and length L ≤ α (the paraboloid
/// stretches angles by at most 1 inside the rim), so the chord strays by L² / 8R ≤ α² / 8,
/// which is α² · size · scale / 16 texels. For 0.05 texel: α = 1.13° at size 2048, 2.3° at 512,
/// 0.56° at 8192. The depth the rasterizer interpolates linearly along such an edge differs
/// from the true distance by about α² / 8 of it (5 · 10⁻⁵ at 2048), below the slope bias of
/// any surface not facing the light head on.
pub fn max_edge_angle(size: u32, scale: f32) -> f32 {
    (16.0 * CHORD_TEXELS / (size as f32 * scale)).sqrt()
}

/// Triangles whose edges all subtend at most `max_angle` from `ws_light`, positions (and, when
/// some mesh has them, texture coordinates) as the caster's vertex buffers hold them.
pub struct Tessellation {
    pub ws_positions: Vec<[f32; 3]>,
    /// Per vertex when some input mesh has texture coordinates (zero for the others'), else
    /// empty.
    pub uvs: Vec<[f32; 2]>,
    pub indices: Vec<u32>,
    /// Each input mesh's run of `indices`.
    pub mesh_indices: Vec<Range<u32>>,
}

/// One mesh to tessellate: its positions, its material texture's coordinates per vertex where
/// its caster pass reads them (cut-outs, translucent casters), its triangles.
pub struct CasterMesh<'a> {
    pub ws_positions: &'a [Vec3],
    pub uvs: Option<Vec<Vec2>>,
    pub triangles: &'a [[u32; 3]],
}

/// Splits the triangles of `meshes` by longest-edge bisection, the longest edge measured by
/// the angle it subtends from `ws_light`, and drops those wholly behind `ws_emitter_plane` (a
/// one-sided light's, zero for none: they cast nothing, and a ceiling just above the light
/// would otherwise split into 10⁵ slivers around it). Whether an edge is split depends on the
/// edge alone and it is split at its midpoint, so two triangles sharing an edge split it alike:
/// the result has no T-junctions, hence no cracks for light to leak through (until
/// `MAX_TRIANGLES` stops the splitting). Texture coordinates are split at the same midpoints
/// (they are affine over a triangle, so the map is the same).
pub fn tessellate(meshes: &[CasterMesh<'_>], ws_light: Vec3, ws_emitter_plane: Vec4, max_angle: f32) -> Tessellation {
    let mut positions: Vec<Vec3> = Vec::new();
    let with_uvs = meshes.iter().any(|m| m.uvs.is_some());
    let mut uvs: Vec<Vec2> = Vec::new();
    let mut indices = Vec::new();
    let mut mesh_indices = Vec::with_capacity(meshes.len());
    let casting: Vec<Vec<[u32; 3]>> =
        meshes.iter().map(|m| m.triangles.iter().filter(|t| super::casters::can_cast(ws_emitter_plane, m.ws_positions, t)).copied().collect()).collect();
    let mut count: usize = casting.iter().map(Vec::len).sum();
    for (mesh, triangles) in meshes.iter().zip(casting) {
        let base = positions.len() as u32;
        let first = indices.len() as u32;
        positions.extend_from_slice(mesh.ws_positions);
        if with_uvs {
            match &mesh.uvs {
                Some(mesh_uvs) => uvs.extend_from_slice(mesh_uvs),
                None => uvs.resize(positions.len(), Vec2::ZERO),
            }
        }
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut stack: Vec<[u32; 3]> = triangles.iter().rev().map(|t| t.map(|i| base + i)).collect();
        while let Some(t) = stack.pop() {
            let angle = |i: usize| subtended(positions[t[i] as usize] - ws_light, positions[t[(i + 1) % 3] as usize] - ws_light);
            let (longest, widest) = (0..3).map(|i| (i, angle(i))).fold((0, -1.0), |best, e| if e.1 > best.1 { e } else { best });
            if widest <= max_angle || count >= MAX_TRIANGLES {
                indices.extend_from_slice(&t);
                continue;
            }
            let (a, b, c) = (t[longest], t[(longest + 1) % 3], t[(longest + 2) % 3]);
            let key = (a.min(b), a.max(b));
            let m = *midpoints.entry(key).or_insert_with(|| {
                // (a + b) / 2 is symmetric in a and b, so both neighbours get the same point.
                positions.push(0.5 * (positions[a as usize] + positions[b as usize]));
                if with_uvs {
                    uvs.push(0.5 * (uvs[a as usize] + uvs[b as usize]));
                }
                positions.len() as u32 - 1
            });
            stack.push([m, b, c]);
            stack.push([a, m, c]);
            count += 1;
        }
        mesh_indices.push(first..indices.len() as u32);
    }
    Tessellation {
        ws_positions: positions.iter().map(|p| p.to_array()).collect(),
        uvs: uvs.iter().map(|uv| uv.to_array()).collect(),
        indices,
        mesh_indices,
    }
}

/// The angle between two directions from the light (0 when either is the light itself).
fn subtended(a: Vec3, b: Vec3) -> f32 {
    a.cross(b).length().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 20 m square ground under a light 6 m above it, two triangles.
    fn ground() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![Vec3::new(-10.0, 0.0, -10.0), Vec3::new(10.0, 0.0, -10.0), Vec3::new(10.0, 0.0, 10.0), Vec3::new(-10.0, 0.0, 10.0)];
        (p, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn every_edge_subtends_at_most_the_angle_and_the_area_is_kept() {
        let (p, t) = ground();
        let light = Vec3::new(3.0, 6.0, 2.0);
        let max_angle = max_edge_angle(512, 1.0);
        let out = tessellate(&[CasterMesh { ws_positions: &p, uvs: None, triangles: &t }], light, Vec4::ZERO, max_angle);
        let v = |i: u32| Vec3::from_array(out.ws_positions[i as usize]);
        let mut area = 0.0;
        for tri in out.indices.chunks(3) {
            for i in 0..3 {
                let angle = subtended(v(tri[i]) - light, v(tri[(i + 1) % 3]) - light);
                assert!(angle <= max_angle + 1e-6, "edge of {angle} rad");
            }
            // Winding kept: every piece turns the way the two input triangles do.
            let n = (v(tri[1]) - v(tri[0])).cross(v(tri[2]) - v(tri[0]));
            assert!(n.y < 0.0, "a piece turned over: {n}");
            area += 0.5 * n.length();
        }
        assert!((area - 400.0).abs() < 1e-2, "area {area}");
        let n = out.indices.len() / 3;
        assert!(n > 1000 && n < 100_000, "{n} triangles");
    }

    #[test]
    fn built_in_scenes_stay_far_below_the_budget() {
        for name in ["plane-sphere", "area-light", "cornell", "mesh-on-plane"] {
            let scene = penumbra_scene::builtin::by_name(name).unwrap();
            let light = &scene.lights[0];
            let (ws_light, excluded) = (light.ws_hard_shadow_point(&scene).truncate(), light.emitter_mesh());
            let input: usize = scene.meshes.iter().map(|m| m.triangles.len()).sum();
            let counts: Vec<usize> = [512, 2048, 8192]
                .iter()
                .map(|&size| {
                    let meshes: Vec<CasterMesh> = scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(_, m)| CasterMesh { ws_positions: &m.ws_positions, uvs: None, triangles: &m.triangles }).collect();
                    tessellate(&meshes, ws_light, super::super::casters::emitter_plane(&light.kind), max_edge_angle(size, 1.0)).indices.len() / 3
                })
                .collect();
            eprintln!("{name}: {input} triangles → {counts:?} at sizes 512, 2048, 8192");
            assert!(counts[2] < MAX_TRIANGLES / 8, "{name}: {counts:?}");
        }
    }

    /// Texture coordinates follow the splits: each new vertex's are its position's under the
    /// input's affine map (here u = x / 20 + 0.5, v = z / 20 + 0.5), and each mesh keeps a run of
    /// indices of its own.
    #[test]
    fn texture_coordinates_are_split_with_the_positions() {
        let (p, t) = ground();
        let uvs: Vec<Vec2> = p.iter().map(|q| Vec2::new(q.x, q.z) / 20.0 + 0.5).collect();
        let meshes = [CasterMesh { ws_positions: &p, uvs: None, triangles: &t }, CasterMesh { ws_positions: &p, uvs: Some(uvs), triangles: &t }];
        let out = tessellate(&meshes, Vec3::new(3.0, 6.0, 2.0), Vec4::ZERO, max_edge_angle(256, 1.0));
        assert_eq!(out.uvs.len(), out.ws_positions.len());
        assert_eq!(out.mesh_indices.len(), 2);
        assert_eq!((out.mesh_indices[0].start, out.mesh_indices[0].end, out.mesh_indices[1].end), (0, out.mesh_indices[1].start, out.indices.len() as u32));
        for &i in &out.indices[out.mesh_indices[1].start as usize..] {
            let q = Vec3::from_array(out.ws_positions[i as usize]);
            let expected = Vec2::new(q.x, q.z) / 20.0 + 0.5;
            assert!((Vec2::from_array(out.uvs[i as usize]) - expected).length() < 1e-5, "vertex {i} at {q}: uv {:?}", out.uvs[i as usize]);
        }
        for &i in &out.indices[..out.mesh_indices[0].end as usize] {
            assert_eq!(out.uvs[i as usize], [0.0; 2], "the mesh without coordinates reads zeros");
        }
    }

    #[test]
    fn shared_edges_are_split_alike() {
        // Every edge used once is on the square's boundary: no T-junctions inside.
        let (p, t) = ground();
        let out = tessellate(&[CasterMesh { ws_positions: &p, uvs: None, triangles: &t }], Vec3::new(3.0, 6.0, 2.0), Vec4::ZERO, max_edge_angle(256, 1.0));
        let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
        for tri in out.indices.chunks(3) {
            for i in 0..3 {
                let (a, b) = (tri[i], tri[(i + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        for ((a, b), n) in uses {
            let (pa, pb) = (Vec3::from_array(out.ws_positions[a as usize]), Vec3::from_array(out.ws_positions[b as usize]));
            let on_boundary = |q: Vec3| q.x.abs().max(q.z.abs()) > 10.0 - 1e-4;
            assert!(n == 2 || (n == 1 && on_boundary(pa) && on_boundary(pb)), "edge {pa} {pb} used {n} times");
        }
    }
}
