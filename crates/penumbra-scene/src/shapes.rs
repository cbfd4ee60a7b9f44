//! Mesh builders (boxes, quads, spheres, disks), the visible geometry of area lights, and
//! normal generation for sources that have none.
//!
//! Every builder returns front faces wound counter-clockwise seen from the side their normal
//! points to (the convention of [`crate::model`]), with outward normals on closed solids.

use glam::{Quat, Vec3};

use crate::model::{AreaShape, Mesh};

/// Segments around a disk light's rim and around a sphere light's equator.
const LIGHT_SEGMENTS: u32 = 64;
/// Latitude bands of a sphere light.
const LIGHT_RINGS: u32 = 32;

/// Positions, unit vertex normals and triangles of a generated shape, in world space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    pub ws_positions: Vec<Vec3>,
    pub ws_normals: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl Geometry {
    /// Wraps the geometry in a [`Mesh`] without texture coordinates.
    pub fn into_mesh(self, name: &str, material: usize) -> Mesh {
        Mesh {
            name: name.to_string(),
            ws_positions: self.ws_positions,
            ws_normals: self.ws_normals,
            uvs: None,
            lightmap_uvs: None,
            triangles: self.triangles,
            material,
        }
    }

    /// Adds a flat quad wound counter-clockwise seen from the side `ws_facing` points to.
    fn append_quad(&mut self, mut corners: [Vec3; 4], ws_facing: Vec3) {
        let mut normal = newell_normal(&corners);
        if normal.dot(ws_facing) < 0.0 {
            corners.reverse();
            normal = -normal;
        }
        let base = self.ws_positions.len() as u32;
        self.ws_positions.extend(corners);
        self.ws_normals.extend([normal.normalize(); 4]);
        self.triangles.push([base, base + 1, base + 2]);
        self.triangles.push([base, base + 2, base + 3]);
    }
}

/// The parallelogram `center ± u_half ± v_half`, facing `u_half × v_half` (4 vertices).
pub fn quad(ws_center: Vec3, u_half: Vec3, v_half: Vec3) -> Geometry {
    let corners = [
        ws_center - u_half - v_half,
        ws_center + u_half - v_half,
        ws_center + u_half + v_half,
        ws_center - u_half + v_half,
    ];
    quad_corners(corners, u_half.cross(v_half))
}

/// A square of side `2 · half_size` around `ws_center`, facing `ws_normal` (4 vertices).
pub fn plane(ws_center: Vec3, ws_normal: Vec3, half_size: f32) -> Geometry {
    let (u, v) = tangent_frame(ws_normal.normalize());
    quad(ws_center, u * half_size, v * half_size)
}

/// A box of `half_extents` around `ws_center`, rotated by `rotation`: 24 vertices (flat
/// normals, outward), 12 triangles. `Quat::IDENTITY` gives an axis-aligned box.
pub fn cuboid(ws_center: Vec3, half_extents: Vec3, rotation: Quat) -> Geometry {
    let corner = |x: f32, y: f32, z: f32| ws_center + rotation * (half_extents * Vec3::new(x, y, z));
    let bottom = [corner(-1.0, -1.0, -1.0), corner(1.0, -1.0, -1.0), corner(1.0, -1.0, 1.0), corner(-1.0, -1.0, 1.0)];
    let top = [corner(-1.0, 1.0, -1.0), corner(1.0, 1.0, -1.0), corner(1.0, 1.0, 1.0), corner(-1.0, 1.0, 1.0)];
    hexahedron(bottom, top)
}

/// A closed solid with six planar quad faces, given as a bottom and a top ring of corners
/// (`bottom[i]` below `top[i]`, both rings in the same rotational order, either way round).
/// 24 vertices with flat outward normals, 12 triangles.
pub fn hexahedron(bottom: [Vec3; 4], top: [Vec3; 4]) -> Geometry {
    let centroid = (bottom.iter().sum::<Vec3>() + top.iter().sum::<Vec3>()) / 8.0;
    let mut faces = vec![bottom, top];
    for i in 0..4 {
        let j = (i + 1) % 4;
        faces.push([bottom[i], bottom[j], top[j], top[i]]);
    }
    let mut g = Geometry::default();
    for corners in faces {
        let face_center = corners.iter().sum::<Vec3>() / 4.0;
        g.append_quad(corners, face_center - centroid);
    }
    g
}

/// The quad with these (planar or nearly planar) corners, wound to face the side `ws_facing`
/// points to, whichever way the corners go round (4 vertices sharing Newell's normal).
pub fn quad_corners(corners: [Vec3; 4], ws_facing: Vec3) -> Geometry {
    let mut g = Geometry::default();
    g.append_quad(corners, ws_facing);
    g
}

/// A UV sphere with smooth normals: `segments` around the equator (≥ 3), `rings` latitude
/// bands (≥ 2). The poles are single vertices, so no triangle is degenerate.
pub fn uv_sphere(ws_center: Vec3, radius: f32, segments: u32, rings: u32) -> Geometry {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let mut g = Geometry::default();
    let mut push = |dir: Vec3| {
        g.ws_positions.push(ws_center + radius * dir);
        g.ws_normals.push(dir);
    };
    push(Vec3::Y);
    for ring in 1..rings {
        let theta = std::f32::consts::PI * ring as f32 / rings as f32;
        for seg in 0..segments {
            let phi = std::f32::consts::TAU * seg as f32 / segments as f32;
            push(Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin()));
        }
    }
    push(-Vec3::Y);
    let south = g.ws_positions.len() as u32 - 1;
    // Vertex `seg` of ring `ring` (1-based rings between the poles).
    let at = |ring: u32, seg: u32| 1 + (ring - 1) * segments + seg % segments;
    for seg in 0..segments {
        g.triangles.push([0, at(1, seg), at(1, seg + 1)]);
        for ring in 1..rings - 1 {
            let (a, b) = (at(ring, seg), at(ring, seg + 1));
            let (c, d) = (at(ring + 1, seg), at(ring + 1, seg + 1));
            g.triangles.push([a, c, d]);
            g.triangles.push([a, d, b]);
        }
        g.triangles.push([at(rings - 1, seg), south, at(rings - 1, seg + 1)]);
    }
    g
}

/// A disk of `radius` facing `ws_normal`, as a triangle fan of `segments` (≥ 3) triangles
/// around a centre vertex. The regular polygon has the disk's area (its radius is scaled by
/// √(2π / (N sin(2π/N))), as [`crate::radiometry::disk_polygon`]), so an emitter mesh
/// carries the analytic disk's power.
pub fn disk(ws_center: Vec3, ws_normal: Vec3, radius: f32, segments: u32) -> Geometry {
    let segments = segments.max(3);
    let n = ws_normal.normalize();
    let (u, v) = tangent_frame(n);
    let step = std::f32::consts::TAU / segments as f32;
    let polygon_radius = radius * (step / step.sin()).sqrt();
    let mut g = Geometry { ws_positions: vec![ws_center], ws_normals: vec![n], triangles: Vec::new() };
    for seg in 0..segments {
        let phi = step * seg as f32;
        g.ws_positions.push(ws_center + polygon_radius * (phi.cos() * u + phi.sin() * v));
        g.ws_normals.push(n);
        g.triangles.push([0, 1 + seg, 1 + (seg + 1) % segments]);
    }
    g
}

/// The visible emissive geometry of an area light: `(positions, normals, triangles)` with
/// front faces toward the emitting side. Rectangles are exact; disks and spheres are
/// tessellated (64 segments; spheres 32 bands). A [`AreaShape::Mesh`] light *is* its mesh,
/// so it gets empty vectors.
pub fn area_light_mesh(shape: &AreaShape) -> (Vec<Vec3>, Vec<Vec3>, Vec<[u32; 3]>) {
    let g = match *shape {
        AreaShape::Rect { center, u_half, v_half } => quad(center, u_half, v_half),
        AreaShape::Disk { center, normal, radius } => disk(center, normal, radius, LIGHT_SEGMENTS),
        AreaShape::Sphere { center, radius } => uv_sphere(center, radius, LIGHT_SEGMENTS, LIGHT_RINGS),
        AreaShape::Mesh => Geometry::default(),
    };
    (g.ws_positions, g.ws_normals, g.triangles)
}

/// Unnormalized normal of triangle `abc`, counter-clockwise front; its length is twice the area.
pub fn face_normal(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    (b - a).cross(c - a)
}

/// Total area of the triangles.
pub fn surface_area(ws_positions: &[Vec3], triangles: &[[u32; 3]]) -> f32 {
    let corner = |i: u32| ws_positions[i as usize];
    triangles.iter().map(|t| 0.5 * face_normal(corner(t[0]), corner(t[1]), corner(t[2])).length()).sum()
}

/// Smooth vertex normals: the area-weighted mean of the adjacent faces' normals (Max 99,
/// "Weights for computing vertex normals from facet normals"). A vertex with no adjacent
/// non-degenerate face gets a zero vector.
pub fn smooth_normals(ws_positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; ws_positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| ws_positions[i as usize]);
        // Unnormalized face normals weight each face by its area.
        let n = face_normal(a, b, c);
        for &i in t {
            normals[i as usize] += n;
        }
    }
    normals.iter().map(|n| n.normalize_or_zero()).collect()
}

/// Gives every triangle its own three vertices carrying the face normal: the flat normals
/// glTF requires when a primitive has none (glTF 2.0 §3.7.2.1). Texture coordinates follow
/// their vertices.
pub fn flat_shade(mesh: &mut Mesh) {
    let mut ws_positions = Vec::with_capacity(3 * mesh.triangles.len());
    let mut ws_normals = Vec::with_capacity(3 * mesh.triangles.len());
    let mut uvs = mesh.uvs.as_ref().map(|_| Vec::with_capacity(3 * mesh.triangles.len()));
    let mut lightmap_uvs = mesh.lightmap_uvs.as_ref().map(|_| Vec::with_capacity(3 * mesh.triangles.len()));
    for t in &mut mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.ws_positions[i as usize]);
        let n = face_normal(a, b, c).normalize_or_zero();
        if let (Some(out), Some(src)) = (uvs.as_mut(), mesh.uvs.as_ref()) {
            out.extend(t.map(|i| src[i as usize]));
        }
        if let (Some(out), Some(src)) = (lightmap_uvs.as_mut(), mesh.lightmap_uvs.as_ref()) {
            out.extend(t.map(|i| src[i as usize]));
        }
        let base = ws_positions.len() as u32;
        ws_positions.extend([a, b, c]);
        ws_normals.extend([n; 3]);
        *t = [base, base + 1, base + 2];
    }
    mesh.ws_positions = ws_positions;
    mesh.ws_normals = ws_normals;
    mesh.uvs = uvs;
    mesh.lightmap_uvs = lightmap_uvs;
}

/// Unit tangents `(u, v)` with `u × v = n` for a unit `n`.
fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let u = n.any_orthonormal_vector();
    (u, n.cross(u))
}

/// Newell's polygon normal (Sutherland et al. 74): robust for slightly non-planar quads;
/// points to the side the corners wind counter-clockwise.
fn newell_normal(corners: &[Vec3; 4]) -> Vec3 {
    (0..4).map(|i| corners[i].cross(corners[(i + 1) % 4])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// Every face normal agrees with its vertex normals and, for closed solids, points away
    /// from `interior`.
    fn assert_outward(g: &Geometry, interior: Vec3) {
        for t in &g.triangles {
            let [a, b, c] = t.map(|i| g.ws_positions[i as usize]);
            let n = face_normal(a, b, c);
            assert!(n.length() > 1e-6, "degenerate triangle {t:?}");
            assert!(n.dot((a + b + c) / 3.0 - interior) > 0.0, "inward face {t:?}");
            for &i in t {
                assert!(n.normalize().dot(g.ws_normals[i as usize]) > 0.5, "vertex normal disagrees at {i}");
            }
        }
    }

    #[test]
    fn cuboid_has_24_vertices_outward_faces_and_the_right_area() {
        let center = Vec3::new(1.0, 2.0, 3.0);
        let g = cuboid(center, Vec3::new(0.5, 1.0, 2.0), Quat::from_rotation_y(0.4));
        assert_eq!((g.ws_positions.len(), g.triangles.len()), (24, 12));
        assert_outward(&g, center);
        let expected = 2.0 * (1.0 * 2.0 + 1.0 * 4.0 + 2.0 * 4.0);
        assert!((surface_area(&g.ws_positions, &g.triangles) - expected).abs() < 1e-4);
    }

    #[test]
    fn hexahedron_accepts_either_ring_order() {
        let ring = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.0, 1.0), Vec3::Z];
        let up = ring.map(|p| p + Vec3::Y);
        let mut reversed = ring;
        reversed.reverse();
        let mut reversed_up = up;
        reversed_up.reverse();
        for (b, t) in [(ring, up), (reversed, reversed_up)] {
            assert_outward(&hexahedron(b, t), Vec3::splat(0.5));
        }
    }

    #[test]
    fn sphere_is_outward_and_close_to_the_analytic_area() {
        let center = Vec3::new(0.0, 1.0, 0.0);
        let g = uv_sphere(center, 2.0, 64, 32);
        assert_outward(&g, center);
        let area = surface_area(&g.ws_positions, &g.triangles);
        let exact = 4.0 * std::f32::consts::PI * 4.0;
        assert!(area < exact && area > 0.99 * exact, "area {area} vs {exact}");
    }

    #[test]
    fn quad_plane_and_disk_face_their_normal() {
        let n = Vec3::new(1.0, -2.0, 0.5).normalize();
        for g in [plane(Vec3::ONE, n, 3.0), disk(Vec3::ONE, n, 1.5, 16)] {
            for t in &g.triangles {
                let [a, b, c] = t.map(|i| g.ws_positions[i as usize]);
                assert!(face_normal(a, b, c).normalize().dot(n) > 0.9999);
            }
        }
        let area = surface_area(&plane(Vec3::ZERO, n, 3.0).ws_positions, &plane(Vec3::ZERO, n, 3.0).triangles);
        assert!((area - 36.0).abs() < 1e-3);
    }

    #[test]
    fn area_light_meshes_face_the_emitting_side() {
        let rect = AreaShape::Rect { center: Vec3::Y * 3.0, u_half: Vec3::X * 0.5, v_half: Vec3::Z * 0.25 };
        let (p, n, t) = area_light_mesh(&rect);
        assert_eq!(face_normal(p[t[0][0] as usize], p[t[0][1] as usize], p[t[0][2] as usize]).normalize(), -Vec3::Y);
        assert!(n.iter().all(|&n| n == -Vec3::Y));
        assert!((surface_area(&p, &t) - 0.5).abs() < 1e-6);
        let (p, _, t) = area_light_mesh(&AreaShape::Disk { center: Vec3::ZERO, normal: Vec3::X, radius: 1.0 });
        assert_eq!(t.len(), LIGHT_SEGMENTS as usize);
        assert!((surface_area(&p, &t) - std::f32::consts::PI).abs() < 1e-5, "the disk mesh keeps the disk's area");
        assert!(area_light_mesh(&AreaShape::Mesh).0.is_empty());
    }

    #[test]
    fn smooth_normals_weight_faces_by_area() {
        // A big +Y face and a small +X face share vertex 0: the normal leans toward +Y.
        let p = vec![
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, 4.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let n = smooth_normals(&p, &[[0, 1, 2], [0, 3, 4]]);
        let expected = (Vec3::Y * 16.0 + Vec3::X).normalize();
        assert!((n[0] - expected).length() < 1e-6, "{:?}", n[0]);
    }

    #[test]
    fn flat_shade_unwelds_and_keeps_uvs() {
        let mut mesh = quad(Vec3::ZERO, Vec3::X, Vec3::Z).into_mesh("q", 0);
        mesh.uvs = Some(vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]);
        flat_shade(&mut mesh);
        assert_eq!(mesh.ws_positions.len(), 6);
        assert_eq!(mesh.uvs.as_ref().map(Vec::len), Some(6));
        assert_eq!(mesh.uvs.unwrap()[5], Vec2::Y);
        assert!(mesh.ws_normals.iter().all(|&n| (n + Vec3::Y).length() < 1e-6));
    }
}
