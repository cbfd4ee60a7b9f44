//! `--terminator`: with `offset` (the default) no technique, and not the reference, darkens the
//! smooth side of a tessellated sphere that nothing else shadows; with `raw` the reference is
//! the pure geometric truth it always was; flat meshes are alike under both.

mod common;

use common::{Frame, render, render_on, scenes};
use glam::Vec3;
use penumbra::{FrameImages, REGISTRY};
use penumbra_gpu::GpuContext;
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{Camera, Light, LightKind, Material, Projection, Scene};
use penumbra_trace::{ReferenceScene, ReferenceSettings, ShadingPoint};

/// A sphere of `segments` × `segments / 2` facets alone in the dark, a sun from the side: its
/// terminator runs across the middle of the view, and nothing but the sphere can shadow it.
fn lone_sphere(segments: u32) -> Scene {
    let mut scene = Scene { name: format!("sphere {segments}"), ..Default::default() };
    scene.materials.push(Material { name: "grey".into(), base_color: Vec3::splat(0.8), emission: Vec3::ZERO, double_sided: false, ..Default::default() });
    let sphere: Geometry = shapes::uv_sphere(Vec3::ZERO, 1.0, segments, segments / 2);
    scene.meshes.push(sphere.into_mesh("sphere", 0));
    let travel = Vec3::new(-1.0, -0.3, 0.2).normalize();
    scene.lights.push(Light { name: "sun".into(), kind: LightKind::Directional { ws_direction: travel, irradiance: Vec3::splat(3.0) } });
    let projection = Projection::Perspective { yfov: 40f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(20.0) };
    scene.cameras.push(Camera::look_at("main", Vec3::new(0.5, 0.3, 4.0), Vec3::ZERO, Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// Pixels on the sphere (centre, radius) whose smooth normal faces the light by more than
/// `threshold` (N·L toward the light's centre).
fn smooth_side(scene: &Scene, images: &FrameImages, centre: Vec3, radius: f32, threshold: f32) -> Vec<usize> {
    let toward_light = |p: Vec3| match scene.lights[0].ws_hard_shadow_point(scene) {
        h if h.w == 0.0 => h.truncate().normalize(),
        h => (h.truncate() - p).normalize(),
    };
    (0..images.ws_position.len())
        .filter(|&i| {
            images.ws_position[i].is_some_and(|p| {
                // Facets lie inside the sphere by up to 1 − cos(π / segments) of the radius.
                ((p - centre).length() - radius).abs() < 0.03 * radius && images.ws_normal[i].dot(toward_light(p)) > threshold
            })
        })
        .collect()
}

/// The smooth N·L above which no pixel may be darkened. On lavapipe with the offset only
/// shadow_volume darkens any pixel that faces the light at all, up to N·L 0.065 (the 24-facet
/// sphere: its volumes test the shadow point along the camera ray, volume_offset.wgsl); under
/// raw the notches reach far past 0.1.
const THRESHOLD: f32 = 0.1;

/// (scene, its sphere's centre and radius): two built-in scenes, and a lone sphere at three
/// tessellations (12, 24 and 48 facets around).
const CASES: &[(&str, Vec3, f32)] = &[
    ("plane-sphere", Vec3::new(0.0, 1.0, 0.0), 1.0),
    ("area-light", Vec3::new(1.2, 0.7, 0.3), 0.7),
    ("sphere 12", Vec3::ZERO, 1.0),
    ("sphere 24", Vec3::ZERO, 1.0),
    ("sphere 48", Vec3::ZERO, 1.0),
];

fn scene(name: &str) -> Scene {
    match name.strip_prefix("sphere ") {
        Some(segments) => lone_sphere(segments.parse().unwrap()),
        None => scenes::by_name(name).unwrap(),
    }
}

#[test]
fn with_the_offset_no_technique_darkens_the_smooth_side_of_a_sphere() {
    let gpu = GpuContext::new().unwrap();
    let mut failures = Vec::new();
    for &(name, centre, radius) in CASES {
        let threshold = THRESHOLD;
        let scene = scene(name);
        let renderer = common::renderer(&gpu, &scene, Frame::square(160, 7));
        let reference = render_on(&renderer, "reference", &[("light_samples", "64")]);
        let pixels = smooth_side(&scene, &reference, centre, radius, threshold);
        assert!(pixels.len() > 300, "{name}: only {} pixels on the sphere's smooth side", pixels.len());
        for technique in REGISTRY.iter().map(|t| t.name) {
            let images = if technique == "reference" { reference.clone() } else { render_on(&renderer, technique, &[]) };
            let darkened = pixels.iter().filter(|&&i| images.visibility[0][i] < 0.999).count();
            eprintln!("{name} {technique}: {darkened} of {} smooth-side pixels (N·L > {threshold}) darkened", pixels.len());
            if darkened > 0 {
                failures.push(format!("{name} {technique}: {darkened} pixels"));
            }
        }
    }
    assert!(failures.is_empty(), "darkened the smooth side: {failures:?}");
}

#[test]
fn without_the_offset_the_terminator_notches_show() {
    // The test above must be able to fail: under raw the facets shadow their own smooth side.
    let gpu = GpuContext::new().unwrap();
    let scene = lone_sphere(12);
    let reference = render(&gpu, &scene, Frame::square(160, 7).raw(), "reference", &[]);
    let volumes = render(&gpu, &scene, Frame::square(160, 7).raw(), "shadow_volume", &[]);
    let pixels = smooth_side(&scene, &reference, Vec3::ZERO, 1.0, THRESHOLD);
    for (what, images) in [("reference", &reference), ("shadow_volume", &volumes)] {
        let darkened = pixels.iter().filter(|&&i| images.visibility[0][i] < 0.999).count();
        eprintln!("raw {what}: {darkened} of {} smooth-side pixels (N·L > {THRESHOLD}) darkened", pixels.len());
        assert!(darkened > 20, "raw {what}: only {darkened} notch pixels");
    }
}

#[test]
fn with_raw_the_reference_traces_from_the_triangles_themselves() {
    // Raw is today's behaviour: S_l from shadow rays that start at the G-buffer's own points.
    let gpu = GpuContext::new().unwrap();
    for name in ["plane-sphere", "area-light", "mesh-on-plane"] {
        let scene = scenes::by_name(name).unwrap();
        let frame = Frame::square(64, 7).raw();
        let images = render(&gpu, &scene, frame, "reference", &[("light_samples", "16")]);
        let points: Vec<Option<ShadingPoint>> =
            images.ws_position.iter().zip(&images.ws_normal).map(|(p, n)| p.map(|p| ShadingPoint::at(p, *n))).collect();
        let tracer = ReferenceScene::new(&scene).unwrap();
        let settings = ReferenceSettings { light_samples: 16, seed: 7 };
        let lit = penumbra_trace::gbuffer_lighting(&tracer, &points, &settings, &|_| {}, &Default::default()).unwrap();
        assert_eq!(lit.visibility, images.visibility, "{name}: raw's reference is not the triangles' own");
    }
}

#[test]
fn flat_meshes_are_alike_under_both() {
    let gpu = GpuContext::new().unwrap();
    let scene = scenes::by_name("mesh-on-plane-flat").unwrap();
    for technique in ["reference", "shadow_map", "shadow_volume"] {
        let offset = render(&gpu, &scene, Frame::square(96, 7), technique, &[]);
        let raw = render(&gpu, &scene, Frame::square(96, 7).raw(), technique, &[]);
        assert_eq!(offset.visibility, raw.visibility, "{technique}: a flat mesh moved");
    }
}
