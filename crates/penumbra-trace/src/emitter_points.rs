//! Fixed points on an area light's emitter: the N point lights `multi_point` replaces an area
//! light with, and the same points the reference traces to with `light_points=N`, so that the
//! two can be compared pixel for pixel.
//!
//! The points are area-uniform (each stands for A/N of the emitter), drawn once per light from
//! a stratified grid (jittered by a stream keyed by the seed and the light) or the Halton
//! sequence in bases 2 and 3, through the same area-preserving maps the reference samples with:
//! the rectangle's parallelogram, Shirley & Chiu's concentric disk, the sphere's cylindrical
//! equal-area map, and a mesh's triangles by area. Each point emits into one side of its
//! emitter (a two-sided emitter gets every point twice, once per side) and sits a small
//! distance off the surface on that side, so that the emitter's own mesh, which is in the
//! scene as a caster, never shadows its own point lights.

use crate::rng::Pcg32;
use crate::sampling::{concentric_disk, stratified_2d, uniform_triangle};
use glam::{Vec2, Vec3};
use penumbra_scene::{AreaLight, AreaShape, Scene};

/// How the points are placed (`pattern`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub enum PointPattern {
    /// One point jittered in each cell of an m × m grid (the rest uniform when N is not a square).
    Stratified,
    /// The Halton sequence in bases 2 and 3 (points 1..=N), low-discrepancy for any N.
    Halton,
}

/// One point light on an emitter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterPoint {
    /// Where the point light is: on the emitter, `offset` off it on its emitting side.
    pub ws_position: Vec3,
    /// Unit normal of the emitting side: the point lights the half-space it faces.
    pub ws_normal: Vec3,
}

/// How far a point sits off its emitter, relative to the emitter's size (√area): far enough
/// for any caster pass's precision, far below any penumbra's scale.
pub const OFFSET_RELATIVE: f32 = 1e-3;

/// The light the point stands in for, as one sample of the irradiance integral: its kernel
/// k = cos θ cos θ′ / r² at receiver point `ws_p` with unit normal `ws_n`, 0 where the receiver
/// is not in front of the point's emitting side or the point is below the receiver's horizon.
/// S_l = Σ V_i k_i / Σ k_i over a light's points (the ratio estimator of the reference).
pub fn kernel(point: &EmitterPoint, ws_p: Vec3, ws_n: Vec3) -> f32 {
    let to_q = point.ws_position - ws_p;
    let r2 = to_q.length_squared();
    let cos_receiver = ws_n.dot(to_q);
    let cos_emitter = -point.ws_normal.dot(to_q);
    if cos_receiver <= 0.0 || cos_emitter <= 0.0 || r2 <= 0.0 {
        return 0.0;
    }
    // Both cosines still scaled by r: divide by r⁴.
    cos_receiver * cos_emitter / (r2 * r2)
}

/// Point `index` (0-based) of the Halton sequence in `base`, skipping the origin.
pub fn halton(index: u32, base: u32) -> f32 {
    let (mut i, mut f, mut r) = (index + 1, 1.0f64, 0.0f64);
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r as f32
}

/// The emitter's area [m²] (a sphere's whole surface, a mesh's triangles).
pub fn emitter_area(scene: &Scene, light: &AreaLight) -> f32 {
    match light.shape {
        AreaShape::Rect { u_half, v_half, .. } => 4.0 * u_half.cross(v_half).length(),
        AreaShape::Disk { radius, .. } => std::f32::consts::PI * radius * radius,
        AreaShape::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
        AreaShape::Mesh => {
            let mesh = &scene.meshes[light.mesh];
            let corner = |t: &[u32; 3], k: usize| mesh.ws_positions[t[k] as usize];
            mesh.triangles.iter().map(|t| 0.5 * (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0)).length()).sum()
        }
    }
}

/// `count` points on `light`'s emitter (twice that for a two-sided one), the same for the same
/// (light index, count, pattern, seed).
pub fn emitter_points(scene: &Scene, light: &AreaLight, light_index: usize, count: u32, pattern: PointPattern, seed: u64) -> Vec<EmitterPoint> {
    let mut rng = Pcg32::for_key(seed, u64::MAX, light_index as u64 + 1, 0x706f_696e_7473);
    let unit = |i: u32, rng: &mut Pcg32| match pattern {
        PointPattern::Stratified => stratified_2d(i, count, rng),
        PointPattern::Halton => Vec2::new(halton(i, 2), halton(i, 3)),
    };
    let mesh = &scene.meshes[light.mesh];
    let triangles: Vec<[Vec3; 3]> = mesh.triangles.iter().map(|t| t.map(|i| mesh.ws_positions[i as usize])).collect();
    let area = emitter_area(scene, light);
    if area.is_nan() || area <= 0.0 || (light.shape == AreaShape::Mesh && triangles.is_empty()) {
        // No emitter, no points (the techniques refuse such a light before they get here).
        return Vec::new();
    }
    let offset = OFFSET_RELATIVE * area.sqrt();
    // A mesh's triangles by area: the cumulative areas, normalised.
    let mut cdf: Vec<f32> = triangles.iter().scan(0.0, |sum, [a, b, c]| { *sum += 0.5 * (*b - *a).cross(*c - *a).length(); Some(*sum / area) }).collect();
    if let Some(last) = cdf.last_mut() {
        *last = 1.0;
    }
    let mut points = Vec::with_capacity(count as usize * (1 + light.two_sided as usize));
    for i in 0..count {
        let u = unit(i, &mut rng);
        let (ws_q, ws_normal) = match light.shape {
            AreaShape::Rect { center, u_half, v_half } => {
                let s = 2.0 * u - Vec2::ONE;
                (center + s.x * u_half + s.y * v_half, u_half.cross(v_half).normalize())
            }
            AreaShape::Disk { center, normal, radius } => {
                let (tangent, bitangent) = normal.any_orthonormal_pair();
                let d = radius * concentric_disk(u);
                (center + d.x * tangent + d.y * bitangent, normal)
            }
            AreaShape::Sphere { center, radius } => {
                // Archimedes: z uniform in [-1, 1] and φ uniform is area-uniform on the sphere.
                let z = 1.0 - 2.0 * u.x;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = 2.0 * std::f32::consts::PI * u.y;
                let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                (center + radius * n, n)
            }
            AreaShape::Mesh => {
                // The first coordinate picks the triangle (stratified over the CDF), and is
                // rescaled within it to place the point, so the strata stay compact.
                let t = cdf.partition_point(|&c| c <= u.x).min(triangles.len().saturating_sub(1));
                let lo = if t == 0 { 0.0 } else { cdf[t - 1] };
                let within = ((u.x - lo) / (cdf[t] - lo).max(f32::MIN_POSITIVE)).clamp(0.0, 1.0 - f32::EPSILON);
                let [a, b, c] = triangles[t];
                let bary = uniform_triangle(Vec2::new(within, u.y));
                (a + bary.x * (b - a) + bary.y * (c - a), (b - a).cross(c - a).normalize())
            }
        };
        points.push(EmitterPoint { ws_position: ws_q + offset * ws_normal, ws_normal });
        if light.two_sided {
            points.push(EmitterPoint { ws_position: ws_q - offset * ws_normal, ws_normal: -ws_normal });
        }
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;
    use penumbra_scene::radiometry::area_light_irradiance;
    use penumbra_scene::{Light, LightKind, shapes};

    fn scene_with(shape: AreaShape, two_sided: bool) -> (Scene, AreaLight) {
        let (ws_positions, ws_normals, triangles) = shapes::area_light_mesh(&shape);
        let mut scene = Scene::default();
        scene.meshes.push(shapes::Geometry { ws_positions, ws_normals, triangles }.into_mesh("emitter", 0));
        let area = AreaLight { shape, radiance: Vec3::ONE, two_sided, mesh: 0 };
        scene.lights.push(Light { name: "area".into(), kind: LightKind::Area(area.clone()) });
        (scene, area)
    }

    #[test]
    fn halton_is_the_radical_inverse() {
        assert_eq!([halton(0, 2), halton(1, 2), halton(2, 2)], [0.5, 0.25, 0.75]);
        assert!((halton(0, 3) - 1.0 / 3.0).abs() < 1e-7 && (halton(4, 3) - 7.0 / 9.0).abs() < 1e-7);
    }

    #[test]
    fn points_sit_just_off_the_emitting_side_and_two_sided_lights_get_both() {
        let shape = AreaShape::Rect { center: Vec3::new(0.0, 2.0, 0.0), u_half: Vec3::X * 0.5, v_half: -Vec3::Z * 0.25 };
        for pattern in [PointPattern::Stratified, PointPattern::Halton] {
            let (scene, one) = scene_with(shape, false);
            let points = emitter_points(&scene, &one, 0, 16, pattern, 3);
            assert_eq!(points.len(), 16);
            let offset = OFFSET_RELATIVE * (4.0f32 * 0.5 * 0.25).sqrt();
            for p in &points {
                assert!((p.ws_position.y - (2.0 + offset)).abs() < 1e-6 && p.ws_normal == Vec3::Y, "{p:?}");
                assert!(p.ws_position.x.abs() <= 0.5 && p.ws_position.z.abs() <= 0.25);
            }
            let (scene, two) = scene_with(shape, true);
            let both = emitter_points(&scene, &two, 0, 16, pattern, 3);
            assert_eq!(both.len(), 32);
            assert!(both.iter().filter(|p| p.ws_normal == -Vec3::Y && p.ws_position.y < 2.0).count() == 16);
        }
    }

    /// A mesh light's points lie on its triangles, one-sided by their winding, spread by area:
    /// from a receiver below a tilted cube, (A/N) Σ k converges to the closed form.
    #[test]
    fn mesh_light_points_integrate_its_irradiance() {
        let cube = shapes::cuboid(Vec3::new(0.1, 1.4, -0.2), Vec3::new(0.3, 0.2, 0.25), glam::Quat::from_rotation_y(0.6));
        let mut scene = Scene::default();
        scene.meshes.push(cube.into_mesh("emitter", 0));
        let light = AreaLight { shape: AreaShape::Mesh, radiance: Vec3::ONE, two_sided: false, mesh: 0 };
        let area = emitter_area(&scene, &light);
        assert!((area - 2.0 * (0.6 * 0.4 + 0.6 * 0.5 + 0.4 * 0.5)).abs() < 1e-4, "the cube's surface: {area}");
        for pattern in [PointPattern::Stratified, PointPattern::Halton] {
            let points = emitter_points(&scene, &light, 0, 4096, pattern, 2);
            for (p, n) in [(Vec3::ZERO, Vec3::Y), (Vec3::new(1.0, 1.0, 0.5), Vec3::new(-1.0, 0.2, -0.3).normalize())] {
                let estimate = points.iter().map(|q| kernel(q, p, n)).sum::<f32>() * area / 4096.0;
                let closed = area_light_irradiance(&light, &scene.meshes[0], p, n).x;
                assert!((estimate / closed - 1.0).abs() < 0.01, "{pattern:?} from {p}: {estimate} vs {closed}");
            }
        }
    }

    /// Area-uniform points: (A/N) Σ k converges to the closed-form unshadowed irradiance for
    /// every shape, from a receiver below and one beside the light.
    #[test]
    fn the_points_integrate_the_irradiance_of_every_shape() {
        let shapes = [
            AreaShape::Rect { center: Vec3::new(0.2, 2.0, -0.1), u_half: Vec3::new(0.6, 0.0, 0.1), v_half: Vec3::new(0.0, 0.1, 0.4) },
            AreaShape::Disk { center: Vec3::new(-0.3, 1.5, 0.2), normal: Vec3::new(0.2, -1.0, 0.1).normalize(), radius: 0.45 },
            AreaShape::Sphere { center: Vec3::new(0.4, 1.2, 0.3), radius: 0.35 },
        ];
        for shape in shapes {
            let (scene, light) = scene_with(shape, false);
            let area = match shape {
                AreaShape::Rect { u_half, v_half, .. } => 4.0 * u_half.cross(v_half).length(),
                AreaShape::Disk { radius, .. } => std::f32::consts::PI * radius * radius,
                AreaShape::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
                AreaShape::Mesh => unreachable!(),
            };
            for pattern in [PointPattern::Stratified, PointPattern::Halton] {
                let points = emitter_points(&scene, &light, 0, 4096, pattern, 1);
                for (p, n) in [(Vec3::ZERO, Vec3::Y), (Vec3::new(1.2, 0.9, 0.0), Vec3::new(-1.0, 0.5, 0.0).normalize())] {
                    let sum: f32 = points.iter().map(|q| kernel(q, p, n)).sum();
                    let estimate = sum * area / 4096.0;
                    let closed = area_light_irradiance(&light, &scene.meshes[0], p, n).x;
                    assert!((estimate / closed - 1.0).abs() < 0.01, "{shape:?} {pattern:?} from {p}: {estimate} vs {closed}");
                }
            }
        }
    }
}
