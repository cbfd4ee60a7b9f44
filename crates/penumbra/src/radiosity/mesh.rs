//! The scene as radiosity sees it: patches that shoot, split into elements whose corners
//! (vertices) receive.
//!
//! Every scene triangle is split at its edges' midpoints into a patch quadtree until each patch
//! is at most `patch_area`, and each patch further into elements of at most `element_area`
//! (Cohen, Greenberg, Immel & Brock 86's substructuring: few large shooters, many small
//! receivers). Vertices are welded: two triangles of one mesh that share a corner (the same
//! position and normal) share its vertex, and the midpoint of an edge is one vertex for both
//! triangles beside it, so the solution is continuous across a surface and breaks only at its
//! creases. Adaptive subdivision ([`RadiosityMesh::split`]) splits an element again; where its
//! neighbour stays whole, the new midpoint is a T-vertex of the neighbour's edge, which the
//! display closes ([`RadiosityMesh::display_triangles`]) so that the Gouraud surface has
//! neither a crack nor a jump there. A double-sided surface is meshed twice, once per side,
//! the back wound the other way with its normals reversed: each side receives, reflects and
//! shoots its own light.

use glam::{DVec3, Vec3};
use penumbra_scene::Scene;
use penumbra_trace::PrimRef;
use penumbra_trace::form_factor::Element as Disk;
use std::collections::HashMap;

/// A receiving point: a corner of one or more elements.
#[derive(Clone, Copy, Debug)]
pub struct Vertex {
    pub ws_position: DVec3,
    /// Where it receives light: the vertex moved a thousandth of the way toward the centroid
    /// of the triangle it was made for. A vertex on a crease lies in the plane of the wall
    /// beside it and would see that wall edge-on (F = 0), when every point a hair away sees it
    /// as half its hemisphere; inside a surface the move changes nothing measurable.
    pub ws_receiver: DVec3,
    /// The scene triangle it was made on (for the terminator's shadow point).
    pub owner: PrimRef,
    /// Unit shading normal (the mesh's, interpolated along the edges it was split from).
    pub ws_normal: Vec3,
    /// The scene mesh it lies on (its material's albedo).
    pub mesh: u32,
}

/// A leaf of the subdivision: three vertices, wound as the scene triangle it lies on.
#[derive(Clone, Copy, Debug)]
pub struct Element {
    pub vertices: [u32; 3],
    pub patch: u32,
    pub owner: PrimRef,
    /// Adaptive splits below the uniform meshing.
    pub level: u8,
    /// The surface is double-sided: this element is one of its two sides (a copy wound the
    /// other way, with its own vertices, receives on the back).
    pub two_sided: bool,
}

/// A corner of a display triangle: a vertex, or the centroid of the element it closes (whose
/// value is the mean of the element's three corners').
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    Vertex(u32),
    Centroid,
}

/// A shooter: the union of its elements, one scene triangle's piece.
#[derive(Clone, Copy, Debug)]
pub struct Patch {
    pub triangle: [u32; 3],
    pub disk: Disk,
    pub mesh: u32,
}

pub struct RadiosityMesh {
    pub vertices: Vec<Vertex>,
    pub elements: Vec<Element>,
    pub patches: Vec<Patch>,
    /// The vertex at the midpoint of each split edge, by its ends (lower id first).
    midpoints: HashMap<(u32, u32), u32>,
    /// Scene triangles left out for having no area.
    pub dropped: usize,
}

/// The 4^levels pieces `split_levels` makes of a triangle of `area` for pieces at most `most`.
fn levels(area: f64, most: f64) -> u32 {
    if area <= most { 0 } else { ((area / most).log(4.0).ceil() as u32).max(1) }
}

/// The barycentric coordinates of `p` in triangle `t` (p in its plane).
pub fn barycentric(t: [DVec3; 3], p: DVec3) -> [f32; 3] {
    let (e1, e2, d) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let (d11, d12, d22, d1, d2) = (e1.dot(e1), e1.dot(e2), e2.dot(e2), d.dot(e1), d.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det == 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let (b1, b2) = ((d22 * d1 - d12 * d2) / det, (d11 * d2 - d12 * d1) / det);
    [(1.0 - b1 - b2) as f32, b1 as f32, b2 as f32]
}

/// `point` moved a thousandth of the way to `target` ([`Vertex::ws_receiver`]).
fn toward(point: DVec3, target: DVec3) -> DVec3 {
    point + (target - point) * 1e-3
}

fn triangle_area(p: [DVec3; 3]) -> f64 {
    0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
}

impl RadiosityMesh {
    /// How many elements the uniform meshing of `scene` makes (before adaptive subdivision).
    pub fn uniform_count(scene: &Scene, patch_area: f64, element_area: f64) -> u64 {
        let mut count = 0u64;
        for mesh in &scene.meshes {
            let sides = if scene.materials[mesh.material].double_sided { 2 } else { 1 };
            for tri in &mesh.triangles {
                let area = triangle_area(tri.map(|i| mesh.ws_positions[i as usize].as_dvec3()));
                if area > 0.0 {
                    let patch = levels(area, patch_area);
                    let element = levels(area / 4f64.powi(patch as i32), element_area);
                    count = count.saturating_add(sides * 4u64.saturating_pow(patch + element));
                }
            }
        }
        count
    }

    /// The uniform meshing: patches of at most `patch_area`, elements of at most `element_area`.
    pub fn new(scene: &Scene, patch_area: f64, element_area: f64) -> RadiosityMesh {
        let mut out = RadiosityMesh { vertices: Vec::new(), elements: Vec::new(), patches: Vec::new(), midpoints: HashMap::new(), dropped: 0 };
        for (m, mesh) in scene.meshes.iter().enumerate() {
            let two_sided = scene.materials[mesh.material].double_sided;
            for back in [false, true] {
                if back && !two_sided {
                    continue;
                }
                let side = if back { -1.0 } else { 1.0 };
                // Welds corners by position and normal bits: a mesh that repeats a vertex per
                // triangle still gets one continuous surface, a crease (two normals) stays two.
                let mut welded: HashMap<([u32; 3], [u32; 3]), u32> = HashMap::new();
                let mut vertex = |out: &mut RadiosityMesh, i: u32, centroid: DVec3, owner: PrimRef| {
                    let (p, n) = (mesh.ws_positions[i as usize], side * mesh.ws_normals[i as usize]);
                    let key = (p.to_array().map(f32::to_bits), n.to_array().map(f32::to_bits));
                    *welded.entry(key).or_insert_with(|| {
                        out.vertices.push(Vertex { ws_position: p.as_dvec3(), ws_receiver: toward(p.as_dvec3(), centroid), owner, ws_normal: n, mesh: m as u32 });
                        out.vertices.len() as u32 - 1
                    })
                };
                for (t, tri) in mesh.triangles.iter().enumerate() {
                    let area = triangle_area(tri.map(|i| mesh.ws_positions[i as usize].as_dvec3()));
                    if !area.is_finite() || area <= 0.0 {
                        out.dropped += !back as usize;
                        continue;
                    }
                    let centroid = tri.iter().map(|&i| mesh.ws_positions[i as usize].as_dvec3()).sum::<DVec3>() / 3.0;
                    let owner = PrimRef { mesh: m as u32, triangle: t as u32 };
                    let mut corners = tri.map(|i| vertex(&mut out, i, centroid, owner));
                    if back {
                        corners.swap(1, 2);
                    }
                    for patch in out.split_levels(corners, levels(area, patch_area), owner) {
                        let index = out.patches.len() as u32;
                        out.patches.push(Patch { triangle: patch, disk: out.disk(patch), mesh: m as u32 });
                        let element_levels = levels(out.disk(patch).area, element_area);
                        for vertices in out.split_levels(patch, element_levels, owner) {
                            out.elements.push(Element { vertices, patch: index, owner, level: 0, two_sided });
                        }
                    }
                }
            }
        }
        out
    }

    /// The vertex halfway between `a` and `b`, made once for both triangles beside the edge.
    /// `centroid` is the triangle being split's, `owner` the scene triangle it lies on.
    fn midpoint(&mut self, a: u32, b: u32, centroid: DVec3, owner: PrimRef) -> u32 {
        let key = (a.min(b), a.max(b));
        if let Some(&m) = self.midpoints.get(&key) {
            return m;
        }
        let (va, vb) = (self.vertices[key.0 as usize], self.vertices[key.1 as usize]);
        let normal = (va.ws_normal + vb.ws_normal).normalize_or(va.ws_normal);
        let ws_position = (va.ws_position + vb.ws_position) / 2.0;
        self.vertices.push(Vertex { ws_position, ws_receiver: toward(ws_position, centroid), owner, ws_normal: normal, mesh: va.mesh });
        let m = self.vertices.len() as u32 - 1;
        self.midpoints.insert(key, m);
        m
    }

    /// The four midpoint pieces of a triangle, wound as it is.
    fn quarters(&mut self, [a, b, c]: [u32; 3], owner: PrimRef) -> [[u32; 3]; 4] {
        let centroid = self.disk([a, b, c]).ws_center;
        let (ab, bc, ca) = (self.midpoint(a, b, centroid, owner), self.midpoint(b, c, centroid, owner), self.midpoint(c, a, centroid, owner));
        [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
    }

    fn split_levels(&mut self, triangle: [u32; 3], levels: u32, owner: PrimRef) -> Vec<[u32; 3]> {
        let mut pieces = vec![triangle];
        for _ in 0..levels {
            pieces = pieces.into_iter().flat_map(|t| self.quarters(t, owner)).collect();
        }
        pieces
    }

    /// Splits element `e` into its four quarters (it becomes the first; the others are
    /// appended), returning the new elements' indices.
    pub fn split(&mut self, e: usize) -> [usize; 4] {
        let element = self.elements[e];
        let [first, rest @ ..] = self.quarters(element.vertices, element.owner);
        let level = element.level + 1;
        self.elements[e] = Element { vertices: first, level, ..element };
        let start = self.elements.len();
        self.elements.extend(rest.map(|vertices| Element { vertices, level, ..element }));
        [e, start, start + 1, start + 2]
    }

    pub fn positions(&self, triangle: [u32; 3]) -> [DVec3; 3] {
        triangle.map(|v| self.vertices[v as usize].ws_position)
    }

    /// A triangle as a source of light: its centroid, geometric normal and area.
    pub fn disk(&self, triangle: [u32; 3]) -> Disk {
        let p = self.positions(triangle);
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        Disk { ws_center: (p[0] + p[1] + p[2]) / 3.0, ws_normal: cross.normalize_or_zero(), area: 0.5 * cross.length() }
    }

    /// The vertices along edge a → b in order, `a` included and `b` not: the edge's own
    /// midpoints, made by a neighbour split finer than this element.
    fn edge_points(&self, a: u32, b: u32, out: &mut Vec<u32>) {
        match self.midpoints.get(&(a.min(b), a.max(b))) {
            Some(&m) => {
                self.edge_points(a, m, out);
                self.edge_points(m, b, out);
            }
            None => out.push(a),
        }
    }

    /// Triangles to draw, each with the element it belongs to. An element whose edges carry
    /// T-vertices (a finer neighbour's midpoints) becomes a fan from its centroid over its
    /// boundary, every T-vertex a corner, so that neighbours share every vertex along their
    /// common edges: the Gouraud surface is continuous and the rasteriser leaves no crack. (A
    /// fan from one of its own corners would not do: the corner's edges to the far points of
    /// a split edge would pass through the points between.)
    pub fn display_triangles(&self) -> Vec<([Corner; 3], u32)> {
        let mut out = Vec::with_capacity(self.elements.len());
        let mut boundary = Vec::new();
        for (e, element) in self.elements.iter().enumerate() {
            let [a, b, c] = element.vertices;
            boundary.clear();
            self.edge_points(a, b, &mut boundary);
            self.edge_points(b, c, &mut boundary);
            self.edge_points(c, a, &mut boundary);
            if boundary.len() == 3 {
                out.push((element.vertices.map(Corner::Vertex), e as u32));
                continue;
            }
            for k in 0..boundary.len() {
                let (p, q) = (boundary[k], boundary[(k + 1) % boundary.len()]);
                out.push(([Corner::Centroid, Corner::Vertex(p), Corner::Vertex(q)], e as u32));
            }
        }
        out
    }

    /// Where a display corner of element `e` is.
    pub fn corner_position(&self, e: u32, corner: Corner) -> DVec3 {
        match corner {
            Corner::Vertex(v) => self.vertices[v as usize].ws_position,
            Corner::Centroid => self.disk(self.elements[e as usize].vertices).ws_center,
        }
    }

    /// The elements touching each vertex.
    pub fn vertex_elements(&self) -> Vec<Vec<u32>> {
        let mut out = vec![Vec::new(); self.vertices.len()];
        for (e, element) in self.elements.iter().enumerate() {
            for v in element.vertices {
                out[v as usize].push(e as u32);
            }
        }
        out
    }

    /// Each patch's elements.
    pub fn patch_elements(&self) -> Vec<Vec<u32>> {
        let mut out = vec![Vec::new(); self.patches.len()];
        for (e, element) in self.elements.iter().enumerate() {
            out[element.patch as usize].push(e as u32);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use penumbra_scene::{Material, shapes};

    fn cube() -> Scene {
        let mut scene = Scene { name: "cube".into(), ..Default::default() };
        scene.materials.push(Material { name: "white".into(), base_color: Vec3::splat(0.5), emission: Vec3::ZERO, double_sided: false, ..Default::default() });
        scene.meshes.push(shapes::cuboid(Vec3::ZERO, Vec3::ONE, Quat::IDENTITY).into_mesh("cube", 0));
        scene
    }

    #[test]
    fn uniform_meshing_keeps_the_area_bounds_the_pieces_and_welds_the_faces() {
        let scene = cube();
        let mesh = RadiosityMesh::new(&scene, 0.5, 0.05);
        let area = |t| mesh.disk(t).area;
        let total: f64 = mesh.elements.iter().map(|e| area(e.vertices)).sum();
        assert!((total - 24.0).abs() < 1e-9, "{total}");
        assert!(mesh.elements.iter().all(|e| area(e.vertices) <= 0.05 + 1e-12));
        assert!(mesh.patches.iter().all(|p| p.disk.area <= 0.5 + 1e-12));
        assert_eq!(mesh.elements.len() as u64, RadiosityMesh::uniform_count(&scene, 0.5, 0.05));
        let patch_area: f64 = mesh.patch_elements().iter().enumerate().map(|(p, es)| es.iter().map(|&e| area(mesh.elements[e as usize].vertices)).sum::<f64>() - mesh.patches[p].disk.area).map(f64::abs).sum();
        assert!(patch_area < 1e-9, "a patch is the union of its elements");
        // Each face's two triangles split three levels deep (64 elements each) make one welded
        // 8 × 8 grid: (8 + 1)² vertices, none shared with the next face across the crease.
        assert_eq!(mesh.elements.len(), 6 * 2 * 64);
        assert_eq!(mesh.vertices.len(), 6 * 9 * 9);
    }

    #[test]
    fn t_vertices_are_closed_for_display() {
        let scene = cube();
        let mut mesh = RadiosityMesh::new(&scene, 24.0, 3.0);
        let before = mesh.display_triangles().len();
        assert_eq!(before, mesh.elements.len());
        // Split one element twice (its first quarter again): its neighbours' edges gain one or
        // three T-vertices, and the display's triangles still tile exactly the same area.
        let [first, ..] = mesh.split(0);
        mesh.split(first);
        let display = mesh.display_triangles();
        let positions = |(t, e): &([Corner; 3], u32)| t.map(|c| mesh.corner_position(*e, c));
        let area = |p: [DVec3; 3]| 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        assert!(display.iter().all(|d| area(positions(d)) > 0.0), "no display triangle is degenerate");
        let drawn: f64 = display.iter().map(|d| area(positions(d))).sum();
        assert!((drawn - 24.0).abs() < 1e-9, "{drawn}");
        let fans = display.len() - mesh.elements.len();
        assert!(fans >= 2, "the neighbours became fans ({fans} more triangles)");
        // Every display edge that lies inside the face is shared by exactly two triangles: no
        // T-junction left.
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for (t, _) in &display {
            for k in 0..3 {
                if let (Corner::Vertex(a), Corner::Vertex(b)) = (t[k], t[(k + 1) % 3]) {
                    *edges.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
        }
        assert!(edges.values().all(|&n| n <= 2));
        // And no vertex of the same face lies inside another triangle's edge (a T-junction;
        // across a crease the faces' vertices are apart by design).
        for &(a, b) in edges.keys() {
            let (pa, pb) = (mesh.vertices[a as usize].ws_position, mesh.vertices[b as usize].ws_position);
            let face = mesh.vertices[a as usize].ws_normal;
            for (v, vertex) in mesh.vertices.iter().enumerate().filter(|(_, v)| v.ws_normal == face) {
                let (t, d) = ((vertex.ws_position - pa).dot(pb - pa) / (pb - pa).length_squared(), vertex.ws_position - pa);
                let inside = t > 1e-9 && t < 1.0 - 1e-9 && (d - (pb - pa) * t).length() < 1e-9;
                assert!(!inside, "vertex {v} lies inside edge {a}–{b}");
            }
        }
    }
}
