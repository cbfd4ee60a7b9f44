//! A cut-out mesh's solid part as an opaque triangle mesh: each triangle's footprint on the
//! texel grid (texel_grid.rs) intersected with the triangle in texel space (i_overlay, non-zero
//! fill), triangulated (i_triangle) and carried back onto the triangle in 3D by the inverse of
//! its affine uv map (barycentric coordinates). A triangle wholly solid stays itself, with its
//! own vertices; one wholly in a hole is dropped.
//!
//! Points the overlay leaves within [`SNAP`] (barycentric) of the triangle's edges or corners
//! are put on them: a corner is the mesh's own vertex, a point on an edge is interpolated from
//! the edge's lexicographically smaller end, so two triangles sharing an edge (and its uvs) put
//! the points where the edge crosses a texel boundary at the same place, and the shadow volumes'
//! vertex weld joins them.

use super::texel_grid::{AlphaGrid, Contour};
use glam::{DVec2, Vec3};
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::single::SingleFloatOverlay;
use i_triangle::float::triangulatable::Triangulatable;
use penumbra_scene::{Mesh, Scene};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Barycentric coordinates this close to 0 are 0 (the overlay's integer grid rounds points on
/// an edge off it by about 10⁻⁸ of the footprint).
const SNAP: f64 = 1e-6;

/// The texels a mesh's triangles may cover, per triangle of the budget: past it the mesh is not
/// cut (a texture repeated a thousand times over a ground would scan billions of texels).
pub const TEXELS_PER_BUDGET_TRIANGLE: u64 = 64;

/// One triangle's solid part.
#[derive(Clone, Debug, PartialEq)]
pub enum TriangleSolid {
    Whole,
    Empty,
    /// Triangles in barycentric coordinates (b1, b2), counter-clockwise.
    Parts(Vec<[DVec2; 3]>),
    /// The overlay panicked (it should not): the triangle is cast whole, and counted.
    Failed,
}

/// The solid part of a cut-out mesh, in world space: the mesh's own vertices first (a whole
/// triangle keeps its indices), then the vertices of the cut triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SolidMesh {
    pub ws_positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, the mesh triangle it lies on.
    pub source_triangles: Vec<u32>,
    pub stats: SolidStats,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolidStats {
    pub whole: usize,
    pub empty: usize,
    pub cut: usize,
    /// Triangles whose overlay failed, kept whole.
    pub failed: usize,
}

/// Why a mesh was not cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exceeded {
    /// Its triangles cover this many texels, more than TEXELS_PER_BUDGET_TRIANGLE × budget.
    Texels(u64),
    /// It needs more than the budget of pieces (solid runs, cut cells) or triangles.
    Triangles,
}

/// The solid part of triangle `tri_texel` (texel space, uv × size) on `grid`.
pub fn triangle_solid(grid: &AlphaGrid<'_>, tri_texel: [DVec2; 3], pieces_left: &AtomicUsize) -> Result<TriangleSolid, Exceeded> {
    let footprint = grid.footprint(&tri_texel);
    if !footprint.any_solid {
        return Ok(TriangleSolid::Empty);
    }
    if !footprint.any_empty {
        return Ok(TriangleSolid::Whole);
    }
    let n = footprint.pieces.len();
    if pieces_left.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |left| left.checked_sub(n)).is_err() {
        return Err(Exceeded::Triangles);
    }
    let [x0, x1, x2] = tri_texel;
    let area = 0.5 * (x1 - x0).perp_dot(x2 - x0);
    let subject: Contour = if area > 0.0 { tri_texel.map(|p| p.to_array()).to_vec() } else { [x0, x2, x1].map(|p| p.to_array()).to_vec() };
    let shapes = subject.overlay(&footprint.pieces, OverlayRule::Intersect, FillRule::NonZero);
    let to_bary = barycentric_map(tri_texel);
    let mut parts = Vec::new();
    let mut solid_area = 0.0;
    for shape in &shapes {
        let mesh = shape.triangulate().to_triangulation::<u32>();
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| to_bary(DVec2::from_array(mesh.points[t[k] as usize])));
            let doubled = (b - a).perp_dot(c - a);
            solid_area += 0.5 * doubled.abs();
            parts.push(if doubled >= 0.0 { [a, b, c] } else { [a, c, b] });
        }
    }
    // In barycentric coordinates the triangle's area is 1/2.
    Ok(if solid_area >= 0.5 * (1.0 - 1e-9) {
        TriangleSolid::Whole
    } else if parts.is_empty() {
        TriangleSolid::Empty
    } else {
        TriangleSolid::Parts(parts)
    })
}

/// Texel-space point → barycentric (b1, b2) of the triangle (x0, x1, x2).
fn barycentric_map([x0, x1, x2]: [DVec2; 3]) -> impl Fn(DVec2) -> DVec2 {
    let (e1, e2) = (x1 - x0, x2 - x0);
    let det = e1.perp_dot(e2);
    move |p| {
        let d = p - x0;
        DVec2::new(d.perp_dot(e2) / det, e1.perp_dot(d) / det)
    }
}

/// The mesh's texture coordinates for its material's texture, transformed, in texel space, per
/// triangle.
fn texel_triangles(scene: &Scene, mesh: &Mesh, size: DVec2) -> Option<Vec<[DVec2; 3]>> {
    let texture = scene.materials[mesh.material].base_color_texture.as_ref()?;
    let uvs = if texture.tex_coord == 0 { mesh.uvs.as_ref()? } else { mesh.lightmap_uvs.as_ref()? };
    let texel = |i: u32| texture.transform.transform_point2(uvs[i as usize]).as_dvec2() * size;
    Some(mesh.triangles.iter().map(|t| t.map(texel)).collect())
}

/// About the texels (or cells) `triangle_solid` visits for these triangles: each row's slice of
/// a triangle and a cell or two at either end, so its area and twice its height.
fn footprint_texels(triangles: &[[DVec2; 3]]) -> u64 {
    let visited = |t: &[DVec2; 3]| {
        let height = t[0].y.max(t[1].y).max(t[2].y) - t[0].y.min(t[1].y).min(t[2].y);
        let area = 0.5 * (t[1] - t[0]).perp_dot(t[2] - t[0]).abs();
        (area + 2.0 * (height + 2.0)).min(u64::MAX as f64 / 2.0) as u64
    };
    triangles.iter().map(visited).fold(0u64, u64::saturating_add)
}

/// The solid part of cut-out mesh `mesh_index` of `scene`, within `budget` pieces and
/// triangles. Triangles are cut in parallel.
pub fn solid_mesh(scene: &Scene, mesh_index: usize, budget: usize) -> Result<SolidMesh, Exceeded> {
    let mesh = &scene.meshes[mesh_index];
    let material = &scene.materials[mesh.material];
    let whole = || SolidMesh {
        ws_positions: mesh.ws_positions.clone(),
        triangles: mesh.triangles.clone(),
        source_triangles: (0..mesh.triangles.len() as u32).collect(),
        stats: SolidStats { whole: mesh.triangles.len(), ..Default::default() },
    };
    let Some(grid) = AlphaGrid::new(material, &scene.images) else { return Ok(whole()) };
    let Some(texel_tris) = texel_triangles(scene, mesh, grid.size()) else { return Ok(whole()) };
    let texels = footprint_texels(&texel_tris);
    if texels > TEXELS_PER_BUDGET_TRIANGLE.saturating_mul(budget as u64) {
        return Err(Exceeded::Texels(texels));
    }
    let pieces_left = AtomicUsize::new(budget);
    let solids: Vec<Result<TriangleSolid, Exceeded>> = texel_tris
        .par_iter()
        .enumerate()
        .map(|(t, tri)| {
            let [a, b, c] = *tri;
            // A triangle whose texture coordinates have no area reads one line of texels (or one
            // texel): the lookup at its centroid decides it.
            if (b - a).perp_dot(c - a).abs() < 1e-12 * (1.0 + a.abs().max_element()) {
                return Ok(if scene.transmittance_at(mesh_index, t, 1.0 / 3.0, 1.0 / 3.0) == 0.0 { TriangleSolid::Whole } else { TriangleSolid::Empty });
            }
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| triangle_solid(&grid, *tri, &pieces_left))).unwrap_or(Ok(TriangleSolid::Failed))
        })
        .collect();
    let mut out = SolidMesh { ws_positions: mesh.ws_positions.clone(), ..Default::default() };
    for (t, solid) in solids.into_iter().enumerate() {
        match solid? {
            TriangleSolid::Whole => {
                out.triangles.push(mesh.triangles[t]);
                out.source_triangles.push(t as u32);
                out.stats.whole += 1;
            }
            TriangleSolid::Empty => out.stats.empty += 1,
            TriangleSolid::Failed => {
                out.triangles.push(mesh.triangles[t]);
                out.source_triangles.push(t as u32);
                out.stats.failed += 1;
            }
            TriangleSolid::Parts(parts) => {
                out.stats.cut += 1;
                for part in parts {
                    let corners = part.map(|b| place(mesh, t, b, &mut out.ws_positions));
                    out.triangles.push(corners);
                    out.source_triangles.push(t as u32);
                }
            }
        }
        if out.triangles.len() > budget {
            return Err(Exceeded::Triangles);
        }
    }
    Ok(out)
}

/// The vertex at barycentric `b` of triangle `t`: the mesh's own at a corner, else a new one
/// (on an edge, from the edge's lexicographically smaller end).
fn place(mesh: &Mesh, t: usize, b: DVec2, positions: &mut Vec<Vec3>) -> u32 {
    let corners = mesh.triangles[t];
    let snap = |w: f64| if w.abs() < SNAP { 0.0 } else { w };
    let w = [snap(1.0 - b.x - b.y), snap(b.x), snap(b.y)];
    let p = |k: usize| mesh.ws_positions[corners[k] as usize].as_dvec3();
    let zeros: Vec<usize> = (0..3).filter(|&k| w[k] == 0.0).collect();
    let ws = match zeros.as_slice() {
        [a, b] => return corners[3 - a - b],
        [zero] => {
            let (mut from, mut to) = ((zero + 1) % 3, (zero + 2) % 3);
            if p(to).to_array() < p(from).to_array() {
                std::mem::swap(&mut from, &mut to);
            }
            let along = w[to] / (w[from] + w[to]);
            p(from) + (p(to) - p(from)) * along
        }
        _ => p(0) * w[0] + p(1) * w[1] + p(2) * w[2],
    };
    positions.push(ws.as_vec3());
    (positions.len() - 1) as u32
}
