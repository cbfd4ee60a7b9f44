//! The reference's ambient occlusion against closed forms: AO = 1 − Ω⊥(occluder)/π for one
//! convex polygon above the point (Ω⊥ its projected solid angle, Lambert's formula), 1 on an
//! open plane, 1/4 in an inner corner, the radius cutting occluders off, and a translucent
//! occluder letting its transmittance through. z-tests over independent pixel streams, as in
//! closed_forms.rs.

mod common;

use common::{add_material, alpha_material, mean_and_standard_error, scene};
use glam::Vec3;
use penumbra_scene::radiometry::polygon_projected_solid_angle;
use penumbra_scene::shapes;
use penumbra_scene::AlphaMode;
use penumbra_trace::ambient_occlusion::{AoSettings, ambient_occlusion};
use penumbra_trace::{ReferenceScene, ShadingPoint};

/// Independent estimates per check (each pixel key its own stream).
const REPEATS: u64 = 64;
const SAMPLES: u32 = 64;
/// |z| above this fails (two-sided p ≈ 6 · 10⁻⁷).
const Z_MAX: f64 = 5.0;

fn estimates(reference: &ReferenceScene, p: Vec3, n: Vec3, settings: AoSettings) -> Vec<f64> {
    (0..REPEATS).map(|pixel| ambient_occlusion(reference, &ShadingPoint::at(p, n), pixel, &settings) as f64).collect()
}

fn assert_z(values: &[f64], expected: f64, what: &str) {
    let (mean, se) = mean_and_standard_error(values);
    if se == 0.0 {
        assert!((mean - expected).abs() <= 1e-6, "{what}: every estimate is {mean}, expected {expected}");
    } else {
        let z = (mean - expected) / se;
        assert!(z.abs() < Z_MAX, "{what}: mean {mean} ± {se} vs expected {expected} (z = {z:.2})");
    }
}

fn settings() -> AoSettings {
    AoSettings { samples: SAMPLES, ..Default::default() }
}

/// A regular `segments`-gon of radius `radius` at height `height` over the origin, facing down.
fn disk_vertices(height: f32, radius: f32, segments: u32) -> Vec<Vec3> {
    (0..segments)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / segments as f32;
            Vec3::new(radius * a.cos(), height, radius * a.sin())
        })
        .collect()
}

fn polygon(vertices: &[Vec3]) -> shapes::Geometry {
    let triangles = (1..vertices.len() as u32 - 1).map(|i| [0, i, i + 1]).collect();
    shapes::Geometry { ws_positions: vertices.to_vec(), ws_normals: vec![Vec3::NEG_Y; vertices.len()], triangles }
}

#[test]
fn an_open_plane_sees_the_whole_sky() {
    let s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 20.0)], vec![]);
    let reference = ReferenceScene::new(&s).unwrap();
    let values = estimates(&reference, Vec3::ZERO, Vec3::Y, settings());
    assert!(values.iter().all(|&v| v == 1.0), "{values:?}");
}

#[test]
fn under_a_parallel_disk_the_sky_is_its_form_factor_short() {
    for (height, radius) in [(1.0f32, 1.0f32), (0.5, 2.0), (2.0, 0.5)] {
        let vertices = disk_vertices(height, radius, 64);
        let s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 20.0), polygon(&vertices)], vec![]);
        let reference = ReferenceScene::new(&s).unwrap();
        let expected = 1.0 - polygon_projected_solid_angle(Vec3::ZERO, Vec3::Y, &vertices) as f64 / std::f64::consts::PI;
        // The disk's own form factor R²/(R² + d²), for the polygon's: within its 64 sides.
        let disk = (radius * radius / (radius * radius + height * height)) as f64;
        assert!((1.0 - expected - disk).abs() < 0.01, "{expected} vs the disk's 1 − {disk}");
        assert_z(&estimates(&reference, Vec3::ZERO, Vec3::Y, settings()), expected, &format!("disk r {radius} at {height}"));
    }
}

#[test]
fn beside_a_wall_and_in_a_corner() {
    // A wall x = 0 of height 1, 40 wide; points on the floor at distance x from it.
    let wall = [Vec3::new(0.0, 0.0, -20.0), Vec3::new(0.0, 0.0, 20.0), Vec3::new(0.0, 1.0, 20.0), Vec3::new(0.0, 1.0, -20.0)];
    let s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 20.0), shapes::quad_corners(wall, Vec3::X)], vec![]);
    let reference = ReferenceScene::new(&s).unwrap();
    for x in [0.1f32, 0.5, 2.0] {
        let p = Vec3::new(x, 0.0, 0.0);
        let expected = 1.0 - polygon_projected_solid_angle(p, Vec3::Y, &wall) as f64 / std::f64::consts::PI;
        // An infinitely wide wall of height H: F = ½ (1 − x / √(x² + H²)).
        let strip = 0.5 * (1.0 - x as f64 / (x as f64).hypot(1.0));
        assert!((1.0 - expected - strip).abs() < 0.01, "{expected} vs 1 − {strip}");
        assert_z(&estimates(&reference, p, Vec3::Y, settings()), expected, &format!("wall at {x}"));
    }
    // The inner corner of three large perpendicular planes: a quarter of the sky.
    let big = 400.0;
    let x_wall = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, big), Vec3::new(0.0, big, big), Vec3::new(0.0, big, 0.0)];
    let z_wall = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(big, 0.0, 0.0), Vec3::new(big, big, 0.0), Vec3::new(0.0, big, 0.0)];
    let s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, big), shapes::quad_corners(x_wall, Vec3::X), shapes::quad_corners(z_wall, Vec3::Z)], vec![]);
    let reference = ReferenceScene::new(&s).unwrap();
    assert_z(&estimates(&reference, Vec3::new(0.01, 0.0, 0.01), Vec3::Y, settings()), 0.25, "inner corner");
}

#[test]
fn the_radius_cuts_off_what_lies_beyond_it() {
    let vertices = disk_vertices(1.0, 1.0, 64);
    let s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 20.0), polygon(&vertices)], vec![]);
    let reference = ReferenceScene::new(&s).unwrap();
    let near = AoSettings { radius: 0.9, ..settings() };
    assert!(estimates(&reference, Vec3::ZERO, Vec3::Y, near).iter().all(|&v| v == 1.0), "the disk is 1 away, past a radius of 0.9");
    // Within radius √2 every ray that meets the disk (at most √2 away) still counts.
    let far = AoSettings { radius: 1.5, ..settings() };
    let expected = 1.0 - polygon_projected_solid_angle(Vec3::ZERO, Vec3::Y, &vertices) as f64 / std::f64::consts::PI;
    assert_z(&estimates(&reference, Vec3::ZERO, Vec3::Y, far), expected, "radius 1.5");
    // Radius 1.2: only the disk's central part within √(1.2² − 1) ≈ 0.663 of its centre, a
    // coaxial disk of that radius: its form factor.
    let r = (1.2f64 * 1.2 - 1.0).sqrt();
    let mid = AoSettings { radius: 1.2, ..settings() };
    let inner = disk_vertices(1.0, r as f32, 256);
    let expected = 1.0 - polygon_projected_solid_angle(Vec3::ZERO, Vec3::Y, &inner) as f64 / std::f64::consts::PI;
    assert_z(&estimates(&reference, Vec3::ZERO, Vec3::Y, mid), expected, "radius 1.2");
}

#[test]
fn a_translucent_occluder_lets_its_transmittance_through() {
    let vertices = disk_vertices(1.0, 1.0, 64);
    let mut s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 20.0)], vec![]);
    let pane = add_material(&mut s, alpha_material(AlphaMode::Blend, 0.25));
    s.meshes.push(polygon(&vertices).into_mesh("pane", pane));
    let reference = ReferenceScene::new(&s).unwrap();
    let blocked = polygon_projected_solid_angle(Vec3::ZERO, Vec3::Y, &vertices) as f64 / std::f64::consts::PI;
    // α 0.25 lets 0.75 through.
    assert_z(&estimates(&reference, Vec3::ZERO, Vec3::Y, settings()), 1.0 - 0.25 * blocked, "translucent disk");
}

#[test]
fn the_same_key_gives_the_same_bits_and_another_seed_other_bits() {
    let vertices = disk_vertices(1.0, 1.0, 64);
    let s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 20.0), polygon(&vertices)], vec![]);
    let reference = ReferenceScene::new(&s).unwrap();
    let a = estimates(&reference, Vec3::ZERO, Vec3::Y, settings());
    assert_eq!(a, estimates(&reference, Vec3::ZERO, Vec3::Y, settings()));
    assert_ne!(a, estimates(&reference, Vec3::ZERO, Vec3::Y, AoSettings { seed: 9, ..settings() }));
}
