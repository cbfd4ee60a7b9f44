//! The reference against closed forms: penumbrae behind straight edges (S_l as the ratio of
//! the visible part's irradiance to the whole light's, by Lambert's polygon formula, and the
//! visible-area fractions derived below) and unshadowed irradiance of every area-light shape against
//! `penumbra_scene::radiometry`, with statistical tests that use the estimator's own variance
//! (Mitsuba's `z_test` style) rather than loose constants.

mod common;

use common::{add_area_light, add_emitter_mesh, lighting, mean_and_standard_error, scene};
use glam::{Quat, Vec3};
use penumbra_scene::radiometry::{area_light_irradiance, polygon_projected_solid_angle};
use penumbra_scene::shapes;
use penumbra_scene::{AreaShape, LightKind};
use penumbra_trace::ReferenceScene;
use std::f64::consts::PI;

/// Independent estimates per point: each pixel draws its own stream, so the K estimates are
/// i.i.d. and their sample variance gives the standard error of their mean.
const REPEATS: usize = 48;
/// The irradiance tests take more repeats, so that a 1 % bias is a z of about 5 or more.
const IRRADIANCE_REPEATS: usize = 400;
/// |z| above this fails; two-sided p ≈ 6 · 10⁻⁷ per check, so the ~60 checks below give a
/// false failure about once in 30 000 runs (never, for a fixed seed).
const Z_MAX: f64 = 5.0;

/// z-test of `values` (i.i.d. estimates) against `expected`. Where every estimate is the same
/// (no variance: fully lit or fully shadowed points), they must equal `expected` exactly.
fn assert_z(values: &[f64], expected: f64, what: &str) {
    let (mean, se) = mean_and_standard_error(values);
    if se == 0.0 {
        assert!(
            (mean - expected).abs() <= 1e-6 * expected.abs().max(1.0),
            "{what}: every estimate is {mean}, expected {expected}"
        );
    } else {
        let z = (mean - expected) / se;
        assert!(z.abs() < Z_MAX, "{what}: mean {mean} ± {se} vs expected {expected} (z = {z:.2})");
    }
}

/// S_l and the visible area fraction at `p` (normal +Y) from light 0, `REPEATS` times each
/// with independent streams.
fn visibility_samples(reference: &ReferenceScene, p: Vec3, light_samples: u32) -> (Vec<f64>, Vec<f64>) {
    let points = vec![(p, Vec3::Y); REPEATS];
    let out = lighting(reference, &points, light_samples, 7);
    let f64s = |v: &[f32]| v.iter().map(|&s| s as f64).collect();
    (f64s(&out.visibility[0]), f64s(&out.visible_area[0]))
}

/// S_l in closed form where the visible part of a planar light is a convex polygon:
/// its irradiance over the whole light's (both by Lambert's formula, L_e cancels).
fn irradiance_ratio(p: Vec3, visible: &[Vec3], whole: &[Vec3]) -> f64 {
    if visible.len() < 3 {
        return 0.0;
    }
    polygon_projected_solid_angle(p, Vec3::Y, visible) as f64 / polygon_projected_solid_angle(p, Vec3::Y, whole) as f64
}

/// A light of half-width a at height H and a half-plane occluder at height h that covers
/// x < x_edge. A light point (X, H) is seen from the ground point (x, 0) when the segment
/// crosses y = h at x + (X − x) · h/H ≥ x_edge, i.e. X ≥ x_c = x + (x_edge − x) · H/h.
fn cut_on_light(x: f64, x_edge: f64, light_height: f64, occluder_height: f64) -> f64 {
    x + (x_edge - x) * light_height / occluder_height
}

fn half_plane_occluder(height: f32, x_edge: f32) -> shapes::Geometry {
    let corners =
        [(-60.0, -60.0), (x_edge, -60.0), (x_edge, 60.0), (-60.0, 60.0)].map(|(x, z)| Vec3::new(x, height, z));
    shapes::quad_corners(corners, Vec3::Y)
}

#[test]
fn straight_edge_under_a_rect_light_gives_the_linear_penumbra() {
    let (a, light_height, occluder_height) = (0.5f64, 3.0f64, 1.5f64);
    let mut s = scene(vec![half_plane_occluder(occluder_height as f32, 0.0)], vec![]);
    let shape = AreaShape::Rect { center: Vec3::new(0.0, 3.0, 0.0), u_half: Vec3::X * 0.5, v_half: Vec3::Z * 0.5 };
    add_area_light(&mut s, shape, Vec3::ONE, false);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    // The penumbra spans x_c ∈ [−a, a]: x ∈ [−w/2, w/2] with width w = 2a · h / (H − h).
    let width = 2.0 * a * occluder_height / (light_height - occluder_height);
    let corner = |x: f64, z: f64| Vec3::new(x as f32, light_height as f32, z as f32);
    let whole = [corner(-a, -a), corner(a, -a), corner(a, a), corner(-a, a)];
    let mut weighted_apart = 0;
    for i in -12..=12 {
        let x = 0.0625 * width * i as f64 + 0.01;
        let p = Vec3::new(x as f32, 0.0, 0.3);
        let x_c = cut_on_light(x, 0.0, light_height, occluder_height);
        let area_fraction = ((a - x_c) / (2.0 * a)).clamp(0.0, 1.0);
        // What the receiver sees of the light: the strip X ≥ x_c.
        let cut = x_c.max(-a);
        let visible = if cut >= a { vec![] } else { vec![corner(cut, -a), corner(a, -a), corner(a, a), corner(cut, a)] };
        let expected = irradiance_ratio(p, &visible, &whole);
        let (s, area) = visibility_samples(&reference, p, 256);
        assert_z(&s, expected, &format!("S at x = {x:.3}"));
        assert_z(&area, area_fraction, &format!("visible area at x = {x:.3}"));
        weighted_apart += ((expected - area_fraction).abs() > 0.01) as usize;
        if x.abs() > width / 2.0 {
            // Umbra and full light: no sample may disagree, whatever the noise.
            assert!(
                s.iter().chain(&area).all(|&v| v == expected),
                "x = {x}: outside the penumbra S must be exactly {expected}"
            );
        }
    }
    // The two definitions differ in this penumbra (the lit strip is the nearer, more face-on
    // part of the light on one side): the checks above tell them apart.
    assert!(weighted_apart >= 4, "only {weighted_apart} points where S and the area fraction differ by 1 %");
}

/// Area fraction of the unit-radius-scaled disk on the side X ≥ d of a chord at signed
/// distance d from its centre: (R² acos(d/R) − d √(R² − d²)) / (π R²).
fn circular_segment_fraction(d: f64, radius: f64) -> f64 {
    let d = d.clamp(-radius, radius);
    (radius * radius * (d / radius).acos() - d * (radius * radius - d * d).sqrt()) / (PI * radius * radius)
}

#[test]
fn half_plane_hides_a_circular_segment_of_a_disk_light() {
    let (radius, light_height, occluder_height, x_edge) = (0.5f64, 3.0f64, 1.5f64, 0.1f64);
    let mut s = scene(vec![half_plane_occluder(occluder_height as f32, x_edge as f32)], vec![]);
    let shape = AreaShape::Disk { center: Vec3::new(0.0, 3.0, 0.0), normal: -Vec3::Y, radius: 0.5 };
    add_area_light(&mut s, shape, Vec3::ONE, false);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    for d in [-0.45, -0.3, -0.1, 0.0, 0.12, 0.27, 0.41] {
        // Invert x_c = x + (x_edge − x) · H/h for the receiver x that cuts the disk at d.
        let ratio = light_height / occluder_height;
        let x = (d - x_edge * ratio) / (1.0 - ratio);
        assert!((cut_on_light(x, x_edge, light_height, occluder_height) - d).abs() < 1e-12);
        let p = Vec3::new(x as f32, 0.0, 0.0);
        let (s, area) = visibility_samples(&reference, p, 256);
        assert_z(&area, circular_segment_fraction(d, radius), &format!("visible area with the chord at d = {d}"));
        // S: the segment X ≥ d of a fine polygon of the disk, against the whole polygon.
        let whole = penumbra_scene::radiometry::disk_polygon(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y, 0.5, 1024);
        let segment: Vec<Vec3> = clip_to_x_at_least(&whole, d as f32);
        assert_z(&s, irradiance_ratio(p, &segment, &whole), &format!("S with the chord at d = {d}"));
    }
}

/// The part of a convex polygon with x ≥ `x_min` (Sutherland–Hodgman against one plane).
fn clip_to_x_at_least(polygon: &[Vec3], x_min: f32) -> Vec<Vec3> {
    let mut out = Vec::new();
    for (i, &a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        if a.x >= x_min {
            out.push(a);
        }
        if (a.x >= x_min) != (b.x >= x_min) {
            out.push(a + (b - a) * ((x_min - a.x) / (b.x - a.x)));
        }
    }
    out
}

/// Every light shape, unoccluded (only the emitter's own mesh is in the scene), seen from
/// points above, beside and across the horizon: E converges to the closed form and S is 1
/// exactly wherever part of the light counts (0 where none does).
#[test]
fn unoccluded_irradiance_converges_to_the_closed_form_and_s_is_one() {
    let rect = AreaShape::Rect {
        center: Vec3::new(0.2, 2.0, -0.1),
        u_half: Vec3::new(0.6, 0.0, 0.1),
        v_half: Vec3::new(0.0, 0.1, 0.4),
    };
    let disk = AreaShape::Disk {
        center: Vec3::new(-0.3, 1.5, 0.2),
        normal: Vec3::new(0.2, -1.0, 0.1).normalize(),
        radius: 0.45,
    };
    let sphere = AreaShape::Sphere { center: Vec3::new(0.4, 1.2, 0.3), radius: 0.35 };
    let mut lights: Vec<(String, penumbra_scene::Scene)> = Vec::new();
    for (name, shape, two_sided) in
        [("rect", rect, false), ("two-sided rect", rect, true), ("disk", disk, false), ("sphere", sphere, false)]
    {
        let mut s = scene(vec![], vec![]);
        add_area_light(&mut s, shape, Vec3::new(2.0, 3.0, 4.0), two_sided);
        lights.push((name.into(), s));
    }
    let mut s = scene(vec![], vec![]);
    let cube = shapes::cuboid(Vec3::new(0.1, 1.4, -0.2), Vec3::new(0.3, 0.2, 0.25), Quat::from_rotation_y(0.6));
    add_emitter_mesh(&mut s, cube, AreaShape::Mesh, Vec3::new(2.0, 3.0, 4.0), false);
    lights.push(("cube mesh light".into(), s));

    let receivers = [
        (Vec3::ZERO, Vec3::Y),
        (Vec3::new(1.5, 0.2, 0.8), Vec3::Y),
        (Vec3::new(0.3, 1.0, 0.0), Vec3::new(1.0, 0.4, 0.2).normalize()),
        (Vec3::new(-0.6, 1.3, 0.4), Vec3::new(0.3, 0.1, -1.0).normalize()),
        (Vec3::new(0.0, 3.0, 0.0), Vec3::Y),
    ];
    for (name, s) in &lights {
        let reference = ReferenceScene::new(s).expect("a small scene");
        let LightKind::Area(area) = &s.lights[0].kind else { unreachable!("an area light was added") };
        for &(p, n) in &receivers {
            let closed = area_light_irradiance(area, &s.meshes[area.mesh], p, n).x as f64;
            let out = lighting(&reference, &vec![(p, n); IRRADIANCE_REPEATS], 64, 3);
            let values: Vec<f64> = out.irradiance[0].iter().map(|e| e.x as f64).collect();
            assert_z(&values, closed, &format!("{name} from {p} facing {n}"));
            // S is 1 exactly where any sample counted; a pixel none of whose samples landed on
            // the visible part (possible when little of the light is above the horizon) has
            // S = 0 and no irradiance.
            for (&v, e) in out.visibility[0].iter().zip(&out.irradiance[0]) {
                assert!(v == 1.0 || (v == 0.0 && *e == Vec3::ZERO), "{name} from {p}: S = {v} with E = {e}");
            }
            if closed == 0.0 {
                assert!(
                    out.visibility[0].iter().all(|&v| v == 0.0),
                    "{name} from {p}: S must be 0 where no light counts"
                );
            }
        }
    }
}
