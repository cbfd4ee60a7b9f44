//! The two modes agree, and renders are deterministic: the same seed gives bit-identical
//! output for any thread count.

mod common;

use common::no_progress;
use glam::Vec3;
use penumbra_scene::builtin;
use penumbra_scene::radiometry::{lambertian_radiance, punctual_irradiance};
use penumbra_trace::{
    PixelCamera, ReferenceScene, ReferenceSettings, TracedImage, TracedSettings, gbuffer_lighting, render_traced,
};
use std::sync::atomic::AtomicBool;

const SIZE: (u32, u32) = (40, 30);

fn traced(reference: &ReferenceScene, spp: u32, seed: u64) -> TracedImage {
    let camera = PixelCamera::from_camera(&reference.scene.cameras[0], SIZE.0, SIZE.1);
    // Raw: the G-buffer mode these are compared with starts shadow rays at its own points.
    let settings = TracedSettings { spp, reference: ReferenceSettings { light_samples: 9, seed }, terminator: penumbra_scene::terminator::Terminator::Raw, ambient_occlusion: None };
    render_traced(reference, &camera, &settings, &no_progress, &AtomicBool::new(false)).expect("not cancelled")
}

#[test]
fn traced_points_and_gbuffer_mode_give_identical_visibility() {
    for name in ["plane-sphere", "columns", "spot-room", "area-light", "cornell"] {
        let scene = builtin::by_name(name).expect("built-in");
        let reference = ReferenceScene::new(&scene).expect("a small scene");
        let image = traced(&reference, 1, 5);
        let points: Vec<Option<penumbra_trace::ShadingPoint>> = (0..image.depth.len())
            .map(|i| image.depth[i].is_finite().then(|| penumbra_trace::ShadingPoint::at(image.ws_position[i], image.ws_normal[i])))
            .collect();
        assert!(points.iter().filter(|p| p.is_some()).count() > points.len() / 2, "{name}: the camera sees the scene");
        let settings = ReferenceSettings { light_samples: 9, seed: 5 };
        let gbuffer = gbuffer_lighting(&reference, &points, &settings, &no_progress, &AtomicBool::new(false))
            .expect("not cancelled");
        assert_eq!(gbuffer.visibility, image.visibility, "{name}: traced and G-buffer visibility differ");
        let lit_and_shadowed = image.visibility[0].contains(&0.0) && image.visibility[0].contains(&1.0);
        assert!(lit_and_shadowed, "{name}: the view shows both light and shadow");
    }
}

#[test]
fn same_seed_gives_identical_output_for_any_thread_count() {
    let scene = builtin::by_name("area-light").expect("built-in");
    let reference = ReferenceScene::new(&scene).expect("a small scene");
    let pool = |threads| rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
    let one = pool(1).install(|| traced(&reference, 4, 11));
    let three = pool(3).install(|| traced(&reference, 4, 11));
    assert!(one == three, "1 and 3 threads differ");
    assert!(one == traced(&reference, 4, 11), "two runs differ");
    assert!(one.visibility != traced(&reference, 4, 12).visibility, "a different seed must change the soft shadows");
}

#[test]
fn traced_radiance_is_the_shading_equation_and_emitters_show_their_radiance() {
    // plane-sphere: unshadowed ground pixels show ρ/π · E of the point light exactly.
    let scene = builtin::by_name("plane-sphere").expect("built-in");
    let reference = ReferenceScene::new(&scene).expect("a small scene");
    let image = traced(&reference, 1, 0);
    let ground = &scene.materials[scene.meshes[0].material];
    let mut checked = 0;
    for i in 0..image.depth.len() {
        let (p, n) = (image.ws_position[i], image.ws_normal[i]);
        if image.depth[i].is_finite() && p.y.abs() < 1e-6 && image.visibility[0][i] == 1.0 {
            let e = punctual_irradiance(&scene.lights[0].kind, p, n).expect("a point light");
            assert_eq!(image.radiance[i], lambertian_radiance(ground.base_color, e), "pixel {i}");
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} lit ground pixels");
    assert!(image.depth.iter().any(|d| d.is_infinite()) && image.radiance.contains(&Vec3::ZERO), "background is black");
    // cornell: the camera looks up at the ceiling light, a black emitter of 45 W/(m²·sr).
    let cornell = builtin::by_name("cornell").expect("built-in");
    let image = traced(&ReferenceScene::new(&cornell).expect("a small scene"), 1, 0);
    assert!(image.radiance.iter().any(|&r| r == Vec3::splat(45.0)), "the ceiling light is visible");
}
