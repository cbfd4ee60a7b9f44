//! The shadow terminator (Hanika, "Hacking the shadow terminator", Ray Tracing Gems II, 2021):
//! a mesh with smooth vertex normals shades as the smooth surface they describe, but its flat
//! triangles shadow that surface where it bulges past them, in dark notches near the
//! terminator. Shadow rays (and the rasterised techniques' equivalents) therefore start from
//! the point the vertex normals describe: the surface point moved out to each vertex's tangent
//! plane, weighted by its barycentric coordinates. A flat triangle's point does not move.
//!
//! WGSL twin: `fs_gbuffer_offset` in penumbra's `frame/gbuffer_terminator.wgsl` (the offset h
//! along the shading normal, which `shadow_point` in `common/frame.wgsl` applies).

use glam::Vec3;

/// Where shadow rays start (`--terminator`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Terminator {
    /// From the surface the vertex normals describe (Hanika 2021), as production renderers do.
    #[default]
    Offset,
    /// From the triangle itself: the pure geometric truth, notches included.
    Raw,
}

/// The point of the triangle `vertices` at `barycentrics` moved out to the vertex normals'
/// tangent planes (Hanika 2021): p + Σ bᵢ max(0, (vᵢ − p) · nᵢ) nᵢ, with `normals` the unit
/// vertex normals on the side the point is seen from. Only convex bulges move a point, and a
/// flat triangle's not at all (its vertices' tangent planes hold it).
pub fn shadow_point(vertices: [Vec3; 3], normals: [Vec3; 3], barycentrics: [f32; 3]) -> Vec3 {
    let p = barycentrics[0] * vertices[0] + barycentrics[1] * vertices[1] + barycentrics[2] * vertices[2];
    p + shadow_offset(p, vertices, normals, barycentrics)
}

/// `shadow_point` − p, for a point p of the triangle; exactly zero for a flat triangle (three
/// equal normals), whatever the rounding of p.
pub fn shadow_offset(p: Vec3, vertices: [Vec3; 3], normals: [Vec3; 3], barycentrics: [f32; 3]) -> Vec3 {
    if normals[0] == normals[1] && normals[1] == normals[2] {
        return Vec3::ZERO;
    }
    (0..3).map(|i| barycentrics[i] * (vertices[i] - p).dot(normals[i]).max(0.0) * normals[i]).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_triangles_do_not_move_and_vertices_stay_put() {
        let v = [Vec3::ZERO, Vec3::X, Vec3::Z];
        let n = [Vec3::Y; 3];
        for b in [[1.0 / 3.0; 3], [0.2, 0.3, 0.5], [1.0, 0.0, 0.0]] {
            let p = shadow_point(v, n, b);
            assert!((p - (b[0] * v[0] + b[1] * v[1] + b[2] * v[2])).length() < 1e-7, "{p}");
        }
        // A curved patch's vertices are on the smooth surface already.
        let normals = [Vec3::new(-0.3, 1.0, 0.0).normalize(), Vec3::new(0.3, 1.0, 0.0).normalize(), Vec3::Y];
        assert!((shadow_point(v, normals, [0.0, 1.0, 0.0]) - v[1]).length() < 1e-7);
    }

    #[test]
    fn a_facet_of_a_sphere_moves_out_toward_the_sphere() {
        // A triangle with its corners on the unit sphere: its centre lies inside and moves out
        // to about the sphere (the quadratic patch the construction describes can overshoot a
        // little, which a shadow ray's start does not mind).
        let v = [Vec3::new(1.0, 0.2, 0.0).normalize(), Vec3::new(1.0, -0.1, 0.17).normalize(), Vec3::new(1.0, -0.1, -0.17).normalize()];
        let b = [1.0 / 3.0; 3];
        let inside = (v[0] + v[1] + v[2]) / 3.0;
        let moved = shadow_point(v, v, b);
        assert!(inside.length() < 0.99 && moved.length() > inside.length());
        assert!((moved.length() - 1.0).abs() < 1.0 - inside.length(), "{} {}", inside.length(), moved.length());
    }
}
