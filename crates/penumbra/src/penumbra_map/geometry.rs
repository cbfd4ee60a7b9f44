//! The penumbra pass's triangles for one light, built once on the CPU (the light and the
//! casters do not move between frames): from the light's centre, the silhouette edges of every
//! caster (shadow_volume's edge table and facing test), then per edge a sheet and per convex
//! corner a fan, both reaching `reach` metres beyond the silhouette.
//!
//! The shadow of silhouette point V from the light's point L + w (w an offset on the light,
//! or for a sun an offset of its direction) runs along V − (L + w). The outer penumbra ends
//! where the last of the light is hidden: for an edge, along the ray from the light's point
//! farthest on the occluder's side of the plane through the edge and L (its `extreme`), so the
//! sheet is the edge swept along those rays; around a vertex, the rays from the light's
//! outline (a rect's corners, 12 points of a disk's or sphere's rim): between a convex
//! corner's two sheets, those from the outline between the two edges' extremes (its fan).

use super::PenumbraVertex;
use crate::shadow_map::light_space::LightProjection;
use crate::shadow_volume::adjacency::REVERSED;
use crate::shadow_volume::casters::{self, Caster};
use crate::shadow_volume::silhouette::facing;
use glam::{Vec3, Vec4};
use penumbra_scene::{AreaShape, Light, LightKind, Scene};
use std::collections::HashMap;

/// Points on a round light's outline (disk, sphere, the sun's disk).
pub const RIM_POINTS: usize = 12;

/// Triangles of the fan that fills a convex corner's gap between its two sheets.
const CORNER_STEPS: usize = 4;

/// The casters whose silhouettes cast penumbrae: opaque meshes and cut-outs (their solid
/// texels' polygons), each with its edge table.
pub struct Casters<'a> {
    casters: Vec<Caster<'a>>,
}

impl<'a> Casters<'a> {
    /// Translucent casters keep the hard map's penumbra (its transmittance map): one warning
    /// names their meshes.
    pub fn new(scene: &'a Scene, cutout_budget: usize, blending: bool) -> Casters<'a> {
        let (casters, _) = casters::caster_meshes(scene, "penumbra_map", blending, cutout_budget);
        let (opaque, translucent): (Vec<Caster<'a>>, Vec<Caster<'a>>) = casters.into_iter().partition(|c| c.transmittance == 0.0);
        if !translucent.is_empty() {
            let names: Vec<&str> = translucent.iter().map(|c| scene.meshes[c.mesh].name.as_str()).collect();
            log::warn!("penumbra_map: translucent casters ({}) cast the hard map's penumbra, through its transmittance map (no sheets)", names.join(", "));
        }
        Casters { casters: opaque }
    }
}

/// What a light's penumbra is cast from: its centre and its outline.
pub struct LightShape {
    /// (L, 1) for a light with a position (the map's centre), (−direction, 0) for a sun.
    ws_light: Vec4,
    outline: Outline,
}

enum Outline {
    /// Offsets from the centre.
    Rect { u_half: Vec3, v_half: Vec3 },
    Disk { normal: Vec3, radius: f32 },
    /// Seen from each silhouette point as the disk across its line of sight.
    Sphere { radius: f32 },
    /// Direction offsets of a directional light: a disk of this radius across its direction.
    Sun { tangent_radius: f32 },
}

impl LightShape {
    /// The light's own shape, or with `light_size` > 0 a sphere of that diameter (a sun's:
    /// the tangent of its angular diameter); None for punctual and directional lights without
    /// a `light_size`, whose shadows are the hard map's (as the reference's are).
    pub fn of(scene: &Scene, light: &Light, projection: &LightProjection, light_size: f32) -> Option<LightShape> {
        let centre = projection.ws_position.extend(1.0);
        Some(match &light.kind {
            LightKind::Directional { .. } | LightKind::Point { .. } | LightKind::Spot { .. } if light_size <= 0.0 => return None,
            LightKind::Directional { ws_direction, .. } => {
                LightShape { ws_light: (-ws_direction.normalize()).extend(0.0), outline: Outline::Sun { tangent_radius: 0.5 * light_size } }
            }
            LightKind::Point { .. } | LightKind::Spot { .. } => LightShape { ws_light: centre, outline: Outline::Sphere { radius: 0.5 * light_size } },
            LightKind::Area(_) if light_size > 0.0 => LightShape { ws_light: centre, outline: Outline::Sphere { radius: 0.5 * light_size } },
            LightKind::Area(area) => {
                let outline = match area.shape {
                    AreaShape::Rect { u_half, v_half, .. } => Outline::Rect { u_half, v_half },
                    AreaShape::Disk { normal, radius, .. } => Outline::Disk { normal: normal.normalize(), radius },
                    AreaShape::Sphere { radius, .. } => Outline::Sphere { radius },
                    AreaShape::Mesh => {
                        log::warn!("penumbra_map: mesh light '{}' casts its penumbra as the sphere around its bounding box", light.name);
                        Outline::Sphere { radius: 0.5 * scene.meshes[area.mesh].bounds().extent().length() }
                    }
                };
                LightShape { ws_light: centre, outline }
            }
        })
    }

    /// penumbra.wgsl's `PenumbraLight`: the outline in 2D coordinates (rect corners (±1, ±1),
    /// or the unit 12-gon) on the axes `axis_u`, `axis_v` around `centre`.
    pub fn to_gpu(&self) -> super::GpuPenumbraLight {
        let (kind, u, v, radius) = match self.outline {
            Outline::Rect { u_half, v_half } => (super::OUTLINE_RECT, u_half, v_half, 0.0),
            Outline::Disk { normal, radius } => {
                let (a, b) = normal.any_orthonormal_pair();
                (super::OUTLINE_ROUND, radius * a, radius * b, 0.0)
            }
            Outline::Sphere { radius } => (super::OUTLINE_SPHERE, Vec3::ZERO, Vec3::ZERO, radius),
            Outline::Sun { tangent_radius } => {
                let (a, b) = self.axis(Vec3::ZERO).any_orthonormal_pair();
                (super::OUTLINE_ROUND, tangent_radius * a, tangent_radius * b, 0.0)
            }
        };
        super::GpuPenumbraLight { centre: self.ws_light.to_array(), axis_u: u.to_array(), kind, axis_v: v.to_array(), radius }
    }

    fn is_sun(&self) -> bool {
        self.ws_light.w == 0.0
    }

    /// The direction the light travels toward `v` from its centre (unit for a sun, of length
    /// |v − L| otherwise).
    fn axis(&self, v: Vec3) -> Vec3 {
        if self.is_sun() { -self.ws_light.truncate() } else { v - self.ws_light.truncate() }
    }

    /// Where the shadow of `v` from the light's point at offset `w` lies `reach` metres on.
    fn shadow(&self, v: Vec3, w: Vec3, reach: f32) -> Vec3 {
        let axis = self.axis(v);
        let along = if self.is_sun() { reach } else { reach / axis.length().max(1e-12) };
        v + along * (axis - w)
    }

    /// The offset on the light whose shadow of `v` lies farthest along `out` (unit): the
    /// light's point with the least `w · out`.
    fn extreme(&self, v: Vec3, out: Vec3) -> Vec3 {
        let across = |normal: Vec3, radius: f32| {
            let q = out - out.dot(normal) * normal;
            if q.length_squared() < 1e-24 { Vec3::ZERO } else { -radius * q.normalize() }
        };
        match self.outline {
            Outline::Rect { u_half, v_half } => -(out.dot(u_half).signum() * u_half + out.dot(v_half).signum() * v_half),
            Outline::Disk { normal, radius } => across(normal, radius),
            Outline::Sphere { radius } => across(self.axis(v).normalize_or_zero(), radius),
            Outline::Sun { tangent_radius } => across(self.axis(v), tangent_radius),
        }
    }

    /// The light's outline as offsets, in order around it, as seen from `v`.
    fn outline(&self, v: Vec3) -> Vec<Vec3> {
        let circle = |normal: Vec3, radius: f32| {
            let (a, b) = normal.any_orthonormal_pair();
            (0..RIM_POINTS).map(|i| {
                let t = std::f32::consts::TAU * i as f32 / RIM_POINTS as f32;
                radius * (t.cos() * a + t.sin() * b)
            })
            .collect()
        };
        match self.outline {
            Outline::Rect { u_half, v_half } => vec![u_half + v_half, v_half - u_half, -u_half - v_half, u_half - v_half],
            Outline::Disk { normal, radius } => circle(normal, radius),
            Outline::Sphere { radius } => circle(self.axis(v).normalize_or_zero(), radius),
            Outline::Sun { tangent_radius } => circle(self.axis(v), tangent_radius),
        }
    }
}

/// One silhouette edge: its two (welded) vertices, their indices in the silhouette's corner
/// list, and a point of the face on its occluder side.
struct SilhouetteEdge {
    v: [Vec3; 2],
    corners: [usize; 2],
    inside: Vec3,
}

/// The silhouette edges of every caster seen from the light's centre: edges with one face,
/// and edges between a face that faces the light and one that does not (edge-on faces count
/// as not facing it). The emitter mesh `emitter` casts nothing. Also the silhouette's vertices.
fn silhouettes(casters: &Casters<'_>, emitter: Option<usize>, ws_light: Vec4) -> (Vec<SilhouetteEdge>, Vec<Vec3>) {
    let mut edges = Vec::new();
    let mut vertices = Vec::new();
    for caster in casters.casters.iter().filter(|c| Some(c.mesh) != emitter) {
        let p = &caster.ws_positions;
        let g = &caster.geometry;
        let lit: Vec<bool> = g.welded.iter().map(|t| facing(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize], ws_light) > 0).collect();
        // Each silhouette vertex once, numbered in the order the edges meet it.
        let mut corner_of: HashMap<u32, usize> = HashMap::new();
        for edge in &g.edges {
            let faces = &g.adjacency[edge.first as usize..(edge.first + edge.count) as usize];
            let face = |f: &u32| (f & !REVERSED) as usize;
            let any_lit = faces.iter().any(|f| lit[face(f)]);
            let any_dark = faces.iter().any(|f| !lit[face(f)]);
            if !(faces.len() == 1 || (any_lit && any_dark)) {
                continue;
            }
            // The occluder's side: a lit face's (the silhouette's own), else the one face.
            let f = faces.iter().find(|f| lit[face(f)]).unwrap_or(&faces[0]);
            let t = g.welded[face(f)];
            let third = t.iter().copied().find(|i| !edge.v.contains(i)).unwrap_or(t[0]);
            let corners = edge.v.map(|i| {
                *corner_of.entry(i).or_insert_with(|| {
                    vertices.push(p[i as usize]);
                    vertices.len() - 1
                })
            });
            edges.push(SilhouetteEdge { v: edge.v.map(|i| p[i as usize]), corners, inside: p[third as usize] });
        }
    }
    (edges, vertices)
}

/// The sheets and fans of one light, three vertices a triangle, and its silhouette's edge
/// count; `Err(edges)` when the light has more than `max_edges` silhouette edges. A sheet's
/// vertices carry its edge's direction and outward normal (penumbra.wgsl's coverage clips the
/// light by that line). At a convex corner a fan fills the gap between its two sheets, its
/// vertices carrying both edges (the light is hidden where both lines hide it); a reflex
/// corner needs none (its sheets overlap); an open end or a vertex of several silhouettes gets
/// the whole cone, with a straight edge through the vertex across the mean outward normal of
/// its edges.
pub fn penumbra_geometry(casters: &Casters<'_>, emitter: Option<usize>, shape: &LightShape, reach: f32, max_edges: usize) -> Result<(Vec<PenumbraVertex>, usize), usize> {
    let (edges, corners) = silhouettes(casters, emitter, shape.ws_light);
    if edges.len() > max_edges {
        return Err(edges.len());
    }
    let vertex = |p: Vec3, anchor: Vec3, lines: [(Vec3, Vec3); 2]| PenumbraVertex {
        ws_position: p.to_array(),
        ws_anchor: anchor.to_array(),
        ws_out: lines[0].0.to_array(),
        ws_edge: lines[0].1.to_array(),
        ws_out_2: lines[1].0.to_array(),
        ws_edge_2: lines[1].1.to_array(),
    };
    let none = (Vec3::ZERO, Vec3::ZERO);
    let edge_count = edges.len();
    let mut out = Vec::with_capacity(6 * edges.len() + 3 * RIM_POINTS * corners.len());
    // Per corner, its edges: (the outward normal, the direction away from the corner).
    let mut at_corner: Vec<Vec<(Vec3, Vec3)>> = vec![Vec::new(); corners.len()];
    for SilhouetteEdge { v: [a, b], corners: [ca, cb], inside } in edges {
        // The plane through the edge and the light's centre (or its direction), its normal
        // turned away from the occluder.
        let normal = (b - a).cross(shape.axis(a));
        if normal.length_squared() <= 1e-24 * (b - a).length_squared() * shape.axis(a).length_squared().max(1.0) {
            // An edge pointing at the light casts a line: no sheet.
            continue;
        }
        let o = if normal.dot(inside - a) > 0.0 { -normal.normalize() } else { normal.normalize() };
        let e = (b - a).normalize();
        at_corner[ca].push((o, e));
        at_corner[cb].push((o, -e));
        let far_a = shape.shadow(a, shape.extreme(a, o), reach);
        let far_b = shape.shadow(b, shape.extreme(b, o), reach);
        let line = [(o, e), none];
        out.extend([vertex(a, a, line), vertex(b, b, line), vertex(far_b, b, line), vertex(a, a, line), vertex(far_b, b, line), vertex(far_a, a, line)]);
    }
    for (v, lines) in corners.into_iter().zip(at_corner) {
        let rim = |w: Vec3| shape.shadow(v, w, reach);
        let fan: Vec<Vec3>;
        let corner_lines;
        match lines[..] {
            // A convex corner (each edge leaves it toward the other's occluder side): its
            // sheets part, and the gap between them is the shadow of the vertex from the
            // light's outline between the two edges' extremes, swept with the outward normal.
            [(o1, e1), (o2, e2)] if e2.dot(o1) < 0.0 && e1.dot(o2) < 0.0 => {
                fan = (0..=CORNER_STEPS).map(|i| rim(shape.extreme(v, o1.lerp(o2, i as f32 / CORNER_STEPS as f32).normalize_or(o1)))).collect();
                corner_lines = [(o1, e1), (o2, e2)];
            }
            // A reflex corner: its sheets overlap, no gap.
            [_, _] => continue,
            // An open end or a vertex of several silhouettes: the whole cone, coverage past a
            // straight edge across the mean outward normal.
            _ => {
                let mean = lines.iter().map(|l| l.0).sum::<Vec3>().normalize_or_zero();
                let mut outline: Vec<Vec3> = shape.outline(v).into_iter().map(rim).collect();
                outline.push(outline[0]);
                fan = outline;
                corner_lines = [(mean, mean.cross(shape.axis(v)).normalize_or_zero()), none];
            }
        }
        for pair in fan.windows(2) {
            out.extend([vertex(v, v, corner_lines), vertex(pair[0], v, corner_lines), vertex(pair[1], v, corner_lines)]);
        }
    }
    Ok((out, edge_count))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    /// A unit cube under a 0.2 m sphere light straight above its centre.
    fn cube_under_a_light() -> (Scene, LightShape) {
        let mut scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
        let material = scene.meshes[0].material;
        scene.meshes = vec![penumbra_scene::shapes::cuboid(Vec3::new(0.0, 1.0, 0.0), Vec3::splat(0.5), Quat::IDENTITY).into_mesh("cube", material)];
        let shape = LightShape { ws_light: Vec4::new(0.0, 4.0, 0.0, 1.0), outline: Outline::Sphere { radius: 0.1 } };
        (scene, shape)
    }

    /// Seen from straight above, the cube's silhouette is its top face's 4 edges (its sides
    /// face away), each a sheet hanging outward and down, and its 4 convex corners each a fan.
    #[test]
    fn a_cube_s_silhouette_is_its_top_with_a_sheet_per_edge_and_a_fan_per_corner() {
        let (scene, shape) = cube_under_a_light();
        let casters = Casters::new(&scene, 0, false);
        let (vertices, edges) = penumbra_geometry(&casters, None, &shape, 10.0, 100).unwrap();
        assert_eq!(edges, 4);
        assert_eq!(vertices.len(), 4 * 6 + 4 * 3 * CORNER_STEPS);
        for v in &vertices {
            let (p, anchor, out) = (Vec3::from(v.ws_position), Vec3::from(v.ws_anchor), Vec3::from(v.ws_out));
            // Anchors are the top's corners or on its edges; the far points lie below, outside.
            assert!((anchor.y - 1.5).abs() < 1e-5 && anchor.x.abs() <= 0.5 + 1e-5 && anchor.z.abs() <= 0.5 + 1e-5, "{anchor}");
            assert!(p == anchor || (p.y < anchor.y && (p - anchor).dot(out) > 0.0), "{p} from {anchor}");
            // Outward normals point away from the cube, across the lines of sight.
            assert!(out.dot(anchor - Vec3::new(0.0, 1.5, 0.0)) > 0.0, "{out} at {anchor}");
        }
        assert!(penumbra_geometry(&casters, None, &shape, 10.0, 3) == Err(4), "a budget of 3 edges refuses 4");
    }
}
