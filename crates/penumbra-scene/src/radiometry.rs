//! Closed-form, unshadowed direct lighting of a Lambertian surface point.
//!
//! These are the formulas the GPU shading (`penumbra/src/frame/shade.wgsl`) implements and the
//! tests check renders against. Units as in [`crate::model`]: the outgoing radiance of a
//! Lambertian surface with albedo ρ under irradiance E is `ρ/π · E`.
//!
//! Area lights are polygons (rectangles, emissive triangles) evaluated exactly with Lambert's
//! polygon formula after clipping to the receiver's upper hemisphere (Lambert 1760; Arvo 95,
//! "Applications of irradiance tensors"). Disks are regular polygons with the disk's area
//! ([`DISK_SEGMENTS`] sides), and a sphere is replaced by the disk of its silhouette, which
//! subtends the same directions and so gives the same irradiance.

use crate::model::{AreaLight, AreaShape, LightKind, Mesh};
use glam::Vec3;
use std::f32::consts::PI;

/// Sides of the polygon that stands in for a disk. With the area-preserving radius of
/// [`disk_polygon`] the irradiance error is below 1e-4 relative everywhere we tested.
pub const DISK_SEGMENTS: usize = 64;

/// glTF `KHR_lights_punctual` spot cone: 1 inside `inner`, 0 outside `outer`, and the
/// spec's squared linear ramp in cos(angle) in between.
pub fn spot_attenuation(cos_angle: f32, inner_cone: f32, outer_cone: f32) -> f32 {
    let cos_outer = outer_cone.cos();
    let scale = 1.0 / (inner_cone.cos() - cos_outer).max(1e-3);
    let t = ((cos_angle - cos_outer) * scale).clamp(0.0, 1.0);
    t * t
}

/// Irradiance [W/m²] at `ws_p` with unit normal `ws_n` from a punctual light, without shadows.
/// Area lights return `None`: they need their mesh, see [`area_light_irradiance`].
pub fn punctual_irradiance(kind: &LightKind, ws_p: Vec3, ws_n: Vec3) -> Option<Vec3> {
    match *kind {
        LightKind::Directional { ws_direction, irradiance } => {
            Some(irradiance * ws_n.dot(-ws_direction).max(0.0))
        }
        LightKind::Point { ws_position, intensity } => {
            let to_light = ws_position - ws_p;
            let r2 = to_light.length_squared();
            Some(intensity * (ws_n.dot(to_light) / r2.sqrt()).max(0.0) / r2)
        }
        LightKind::Spot { ws_position, ws_direction, intensity, inner_cone, outer_cone } => {
            let to_light = ws_position - ws_p;
            let r2 = to_light.length_squared();
            let l = to_light / r2.sqrt();
            let cone = spot_attenuation(ws_direction.dot(-l), inner_cone, outer_cone);
            Some(intensity * cone * ws_n.dot(l).max(0.0) / r2)
        }
        LightKind::Area(_) => None,
    }
}

/// Projected solid angle ∫ max(0, cos θ) dω (sr) of a convex polygon seen from `ws_p` with
/// unit normal `ws_n`: the polygon is clipped to the half-space above the tangent plane, then
/// Lambert's formula sums, over the clipped edges, the edge's angle times the cosine between
/// `ws_n` and the normal of the plane through `ws_p` and the edge. Irradiance is L times this.
/// Orientation of the polygon does not matter; emitter sidedness is the caller's business.
pub fn polygon_projected_solid_angle(ws_p: Vec3, ws_n: Vec3, ws_vertices: &[Vec3]) -> f32 {
    let count = ws_vertices.len();
    let mut sum = 0.0;
    let mut exit = None;
    let mut entry = None;
    for i in 0..count {
        let a = ws_vertices[i] - ws_p;
        let b = ws_vertices[(i + 1) % count] - ws_p;
        let (ha, hb) = (ws_n.dot(a), ws_n.dot(b));
        // Sutherland–Hodgman against the tangent plane, streamed edge by edge. A convex
        // polygon leaves and re-enters the half-space at most once; the clipped polygon closes
        // along the horizon from the exit point to the entry point.
        let cross = |a: Vec3, b: Vec3| a + (b - a) * (ha / (ha - hb));
        match (ha > 0.0, hb > 0.0) {
            (true, true) => sum += edge_term(ws_n, a, b),
            (true, false) => {
                let x = cross(a, b);
                sum += edge_term(ws_n, a, x);
                exit = Some(x);
            }
            (false, true) => {
                let x = cross(a, b);
                sum += edge_term(ws_n, x, b);
                entry = Some(x);
            }
            (false, false) => {}
        }
    }
    if let (Some(x_exit), Some(x_entry)) = (exit, entry) {
        sum += edge_term(ws_n, x_exit, x_entry);
    }
    0.5 * sum.abs()
}

/// One edge of Lambert's formula: angle subtended by the edge times n · (unit edge-plane normal).
fn edge_term(n: Vec3, a: Vec3, b: Vec3) -> f32 {
    let (a, b) = (a.normalize_or_zero(), b.normalize_or_zero());
    let c = a.cross(b);
    let sin = c.length();
    if sin <= 0.0 {
        return 0.0;
    }
    // atan2 keeps small angles accurate where acos(dot) loses them in f32.
    sin.atan2(a.dot(b)) * n.dot(c) / sin
}

/// A regular polygon with the disk's area (radius scaled by √(2π / (N sin(2π/N)))), wound
/// counter-clockwise around `normal`.
pub fn disk_polygon(center: Vec3, normal: Vec3, radius: f32, segments: usize) -> Vec<Vec3> {
    let (t, b) = normal.any_orthonormal_pair();
    let step = 2.0 * PI / segments as f32;
    let r = radius * (step / step.sin()).sqrt();
    (0..segments)
        .map(|i| {
            let phi = step * i as f32;
            center + r * (phi.cos() * t + phi.sin() * b)
        })
        .collect()
}

/// The disk a sphere shows to `ws_p`: its silhouette circle, whose plane is (d² − r²)/d from
/// the point. Returns (center, normal toward the point, radius), or `None` inside the sphere.
pub fn sphere_silhouette_disk(ws_p: Vec3, center: Vec3, radius: f32) -> Option<(Vec3, Vec3, f32)> {
    let axis = center - ws_p;
    let d2 = axis.length_squared();
    if d2 <= radius * radius {
        return None;
    }
    let d = d2.sqrt();
    let axis = axis / d;
    let tangent2 = d2 - radius * radius;
    Some((ws_p + axis * (tangent2 / d), -axis, radius * tangent2.sqrt() / d))
}

/// Is `ws_p` strictly on the emitting side of a one-sided plane emitter?
fn on_emitting_side(ws_p: Vec3, on_plane: Vec3, emit_normal: Vec3, two_sided: bool) -> bool {
    let h = (ws_p - on_plane).dot(emit_normal);
    h > 0.0 || (two_sided && h < 0.0)
}

/// Projected solid angle (sr) of an area light seen from `ws_p` (normal `ws_n`), counting only
/// the emitting side. Irradiance is `light.radiance` times this. `mesh` is the light's mesh
/// (used by [`AreaShape::Mesh`] lights).
pub fn area_light_projected_solid_angle(light: &AreaLight, mesh: &Mesh, ws_p: Vec3, ws_n: Vec3) -> f32 {
    match light.shape {
        AreaShape::Rect { center, u_half, v_half } => {
            if !on_emitting_side(ws_p, center, u_half.cross(v_half), light.two_sided) {
                return 0.0;
            }
            let corners = [
                center - u_half - v_half,
                center + u_half - v_half,
                center + u_half + v_half,
                center - u_half + v_half,
            ];
            polygon_projected_solid_angle(ws_p, ws_n, &corners)
        }
        AreaShape::Disk { center, normal, radius } => {
            if !on_emitting_side(ws_p, center, normal, light.two_sided) {
                return 0.0;
            }
            polygon_projected_solid_angle(ws_p, ws_n, &disk_polygon(center, normal, radius, DISK_SEGMENTS))
        }
        AreaShape::Sphere { center, radius } => match sphere_silhouette_disk(ws_p, center, radius) {
            Some((c, n, r)) => polygon_projected_solid_angle(ws_p, ws_n, &disk_polygon(c, n, r, DISK_SEGMENTS)),
            None => 0.0,
        },
        AreaShape::Mesh => mesh
            .triangles
            .iter()
            .map(|t| {
                let v = t.map(|i| mesh.ws_positions[i as usize]);
                let emit_normal = (v[1] - v[0]).cross(v[2] - v[0]);
                if on_emitting_side(ws_p, v[0], emit_normal, light.two_sided) {
                    polygon_projected_solid_angle(ws_p, ws_n, &v)
                } else {
                    0.0
                }
            })
            .sum(),
    }
}

/// Unshadowed irradiance [W/m²] from an area light.
pub fn area_light_irradiance(light: &AreaLight, mesh: &Mesh, ws_p: Vec3, ws_n: Vec3) -> Vec3 {
    light.radiance * area_light_projected_solid_angle(light, mesh, ws_p, ws_n)
}

/// Outgoing radiance of a Lambertian surface: ρ/π · E.
pub fn lambertian_radiance(albedo: Vec3, irradiance: Vec3) -> Vec3 {
    albedo * irradiance / PI
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Midpoint-rule ∫ max(0,cosθ) max(0,cosθ') / r² dA over the parallelogram
    /// o + s·e1 + t·e2 (s,t ∈ [0,1]), emitter normal ±(e1×e2) taken two-sided.
    fn brute_force_parallelogram(p: Vec3, n: Vec3, o: Vec3, e1: Vec3, e2: Vec3, steps: usize) -> f64 {
        let area = e1.cross(e2).length() as f64;
        let emit_n = e1.cross(e2).normalize();
        let mut sum = 0.0f64;
        for i in 0..steps {
            for j in 0..steps {
                let q = o + e1 * ((i as f32 + 0.5) / steps as f32) + e2 * ((j as f32 + 0.5) / steps as f32);
                sum += point_kernel(p, n, q, emit_n);
            }
        }
        sum * area / (steps * steps) as f64
    }

    fn point_kernel(p: Vec3, n: Vec3, q: Vec3, emit_n: Vec3) -> f64 {
        let d = (q - p).as_dvec3();
        let r2 = d.length_squared();
        let w = d / r2.sqrt();
        let cos_r = n.as_dvec3().dot(w).max(0.0);
        let cos_e = emit_n.as_dvec3().dot(-w).abs();
        cos_r * cos_e / r2
    }

    /// Midpoint rule over a triangle's barycentric sub-triangles (each split in steps²).
    fn brute_force_triangle(p: Vec3, n: Vec3, v: [Vec3; 3], steps: usize) -> f64 {
        let emit_n = (v[1] - v[0]).cross(v[2] - v[0]);
        let area = 0.5 * emit_n.length() as f64;
        let emit_n = emit_n.normalize();
        let mut sum = 0.0;
        let mut count = 0usize;
        for i in 0..steps {
            for j in 0..steps - i {
                // upward sub-triangle centroid
                let (a, b) = ((i as f32 + 1.0 / 3.0) / steps as f32, (j as f32 + 1.0 / 3.0) / steps as f32);
                sum += point_kernel(p, n, v[0] + (v[1] - v[0]) * a + (v[2] - v[0]) * b, emit_n);
                count += 1;
                if j + i + 1 < steps {
                    let (a, b) = ((i as f32 + 2.0 / 3.0) / steps as f32, (j as f32 + 2.0 / 3.0) / steps as f32);
                    sum += point_kernel(p, n, v[0] + (v[1] - v[0]) * a + (v[2] - v[0]) * b, emit_n);
                    count += 1;
                }
            }
        }
        sum * area / count as f64
    }

    fn assert_rel(got: f32, want: f64, tol: f64, what: &str) {
        let rel = ((got as f64 - want) / want).abs();
        assert!(rel < tol, "{what}: closed form {got} vs numerical {want} (rel. error {rel:.2e} > {tol:.0e})");
    }

    #[test]
    fn point_light_on_plane_matches_inverse_square_cosine() {
        let kind = LightKind::Point { ws_position: Vec3::new(1.0, 4.0, 0.0), intensity: Vec3::splat(100.0) };
        let e = punctual_irradiance(&kind, Vec3::new(4.0, 0.0, 4.0), Vec3::Y).unwrap();
        // r = (3,4,4)... distance √41, cosθ = 4/√41
        let want = 100.0 * (4.0 / 41f32.sqrt()) / 41.0;
        assert!((e.x - want).abs() < 1e-6 * want, "{e} vs {want}");
    }

    #[test]
    fn spot_cone_follows_gltf_falloff() {
        let (inner, outer) = (0.3f32, 0.5f32);
        assert_eq!(spot_attenuation(0.2f32.cos(), inner, outer), 1.0);
        assert_eq!(spot_attenuation(0.6f32.cos(), inner, outer), 0.0);
        let mid = spot_attenuation(0.4f32.cos(), inner, outer);
        let t = (0.4f32.cos() - outer.cos()) / (inner.cos() - outer.cos());
        assert!((mid - t * t).abs() < 1e-6);
    }

    #[test]
    fn rectangle_matches_numerical_integration_above_and_across_the_horizon() {
        let (o, e1, e2) = (Vec3::new(-0.5, 2.0, -0.5), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0));
        let corners = [o, o + e1, o + e1 + e2, o + e2];
        let cases = [
            (Vec3::ZERO, Vec3::Y),                                // under the centre
            (Vec3::new(1.5, 0.0, 0.7), Vec3::Y),                  // off to the side
            (Vec3::new(0.2, 1.0, 0.1), Vec3::new(1.0, 1.0, 0.0).normalize()), // tilted receiver
            (Vec3::new(0.0, 1.0, 0.0), Vec3::X),                  // horizon cuts the light in half
            (Vec3::new(0.3, 1.8, -0.2), Vec3::new(0.3, 0.2, 0.9).normalize()), // cut off-centre
        ];
        for (p, n) in cases {
            let got = polygon_projected_solid_angle(p, n, &corners);
            let want = brute_force_parallelogram(p, n, o, e1, e2, 1500);
            assert_rel(got, want, 2e-4, &format!("rect from {p} normal {n}"));
        }
    }

    #[test]
    fn triangle_fan_matches_numerical_integration() {
        // a hexagonal fan, tilted, partly behind the receiver's horizon for the second point
        let center = Vec3::new(0.0, 1.5, 0.0);
        let ring: Vec<Vec3> = (0..6)
            .map(|i| {
                let a = i as f32 * PI / 3.0;
                center + Vec3::new(a.cos(), 0.3 * a.sin(), a.sin())
            })
            .collect();
        for (p, n) in [(Vec3::new(0.4, 0.0, 0.3), Vec3::Y), (Vec3::new(0.0, 1.4, 0.0), Vec3::new(0.2, 0.0, 1.0).normalize())] {
            let mut got = 0.0;
            let mut want = 0.0;
            for i in 0..6 {
                let tri = [center, ring[i], ring[(i + 1) % 6]];
                got += polygon_projected_solid_angle(p, n, &tri);
                want += brute_force_triangle(p, n, tri, 600);
            }
            assert_rel(got, want, 5e-4, &format!("fan from {p}"));
        }
    }

    #[test]
    fn disk_on_axis_matches_closed_form() {
        // E/L = π r² / (r² + d²) on the axis of a disk facing the receiver.
        for (r, d) in [(0.5f32, 2.0f32), (1.0, 0.5), (2.0, 3.0)] {
            let light = AreaLight {
                shape: AreaShape::Disk { center: Vec3::new(0.0, d, 0.0), normal: -Vec3::Y, radius: r },
                radiance: Vec3::ONE,
                two_sided: false,
                mesh: 0,
            };
            let got = area_light_projected_solid_angle(&light, &empty_mesh(), Vec3::ZERO, Vec3::Y);
            let want = (PI * r * r / (r * r + d * d)) as f64;
            assert_rel(got, want, 1e-4, &format!("disk r={r} d={d}"));
        }
    }

    #[test]
    fn sphere_matches_inverse_square_when_above_the_horizon() {
        // A sphere fully above the horizon: E/L = π (r/d)² cos θ.
        let (center, radius) = (Vec3::new(1.0, 3.0, 0.5), 0.4f32);
        let light = AreaLight { shape: AreaShape::Sphere { center, radius }, radiance: Vec3::ONE, two_sided: false, mesh: 0 };
        let p = Vec3::ZERO;
        let d = center.length();
        let want = (PI * (radius / d).powi(2) * (center.y / d)) as f64;
        let got = area_light_projected_solid_angle(&light, &empty_mesh(), p, Vec3::Y);
        assert_rel(got, want, 1e-4, "sphere");
    }

    #[test]
    fn one_sided_emitters_are_dark_behind() {
        let light = AreaLight {
            shape: AreaShape::Rect { center: Vec3::new(0.0, 2.0, 0.0), u_half: Vec3::X, v_half: Vec3::Z },
            radiance: Vec3::ONE,
            two_sided: false,
            mesh: 0,
        };
        // u × v = X × Z = -Y: the rectangle emits downward.
        assert!(area_light_projected_solid_angle(&light, &empty_mesh(), Vec3::ZERO, Vec3::Y) > 0.0);
        let above = Vec3::new(0.0, 4.0, 0.0);
        assert_eq!(area_light_projected_solid_angle(&light, &empty_mesh(), above, -Vec3::Y), 0.0);
        let two = AreaLight { two_sided: true, ..light };
        assert!(area_light_projected_solid_angle(&two, &empty_mesh(), above, -Vec3::Y) > 0.0);
    }

    fn empty_mesh() -> Mesh {
        Mesh { name: String::new(), ws_positions: vec![], ws_normals: vec![], uvs: None, lightmap_uvs: None, triangles: vec![], material: 0 }
    }
}
