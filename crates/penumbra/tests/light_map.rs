//! `light_map` against the reference (issue 15): S_l RMSE and misclassified pixels per scene
//! under stated bounds, and the error falling as the texel density doubles.

mod common;

use common::{Frame, foreground, misclassified, render_on, renderer, rmse};
use penumbra_gpu::GpuContext;

/// Per scene at 128², seed 3, the defaults but the density: S_l RMSE bounds at 8, 16 and 32
/// texels per metre, about 1.25 × what lavapipe measures. The error must fall with each
/// doubling.
const CONVERGENCE: &[(&str, [f64; 3])] = &[
    ("plane-sphere", [0.0680, 0.0361, 0.0272]), // lavapipe 0.0544, 0.0288, 0.0218
    ("area-light", [0.0697, 0.0336, 0.0234]),   // lavapipe 0.0558, 0.0269, 0.0187
];

#[test]
fn the_error_falls_as_the_texel_density_doubles() {
    let gpu = GpuContext::new().unwrap();
    for &(name, bounds) in CONVERGENCE {
        let scene = common::scenes::by_name(name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let reference = render_on(&r, "reference", &[]);
        let mask = foreground(&reference);
        let errors: Vec<f64> = ["8", "16", "32"]
            .iter()
            .map(|d| rmse(&render_on(&r, "light_map", &[("texels_per_metre", d), ("cache", "off")]).visibility[0], &reference.visibility[0], &mask))
            .collect();
        eprintln!("{name}: S_l RMSE at 8, 16, 32 texels/m: {errors:.5?}");
        for (i, (&e, &bound)) in errors.iter().zip(&bounds).enumerate() {
            assert!(e <= bound, "{name}: RMSE {e:.5} at {} texels/m over {bound}", 8 << i);
        }
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{name}: the error does not fall with the density: {errors:?}");
    }
}

/// Per scene at 256², seed 3, the defaults: S_l RMSE and misclassified bounds, about 1.25 × what
/// lavapipe measures (misclassified at least 3 pixels more).
const DEFAULTS: &[(&str, f64, f64)] = &[
    // scene, RMSE, misclassified
    ("plane-sphere", 0.0236, 0.00029), // lavapipe 0.01884, 0.0177 %
    // The 200 m ground caps the atlas at max_size = 4096: 13.3 texels/m, the thin distant
    // shadows a texel or two wide.
    ("columns", 0.0533, 0.00157), // lavapipe 0.04263, 0.1193 %
    ("cornell", 0.0307, 0.00026), // lavapipe 0.02459, 0.0163 %
    ("area-light", 0.0267, 0.00082), // lavapipe 0.02136, 0.0598 %
];

#[test]
fn at_the_defaults_each_scene_is_within_its_bounds() {
    let gpu = GpuContext::new().unwrap();
    for &(name, rmse_bound, misclassified_bound) in DEFAULTS {
        let scene = common::scenes::by_name(name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(256, 3));
        let reference = render_on(&r, "reference", &[]);
        let mask = foreground(&reference);
        let images = render_on(&r, "light_map", &[("cache", "off")]);
        let (e, m) = (rmse(&images.visibility[0], &reference.visibility[0], &mask), misclassified(&images.visibility[0], &reference.visibility[0], &mask));
        eprintln!("{name}: S_l RMSE {e:.5}, misclassified {:.4} %", 100.0 * m);
        assert!(e <= rmse_bound, "{name}: RMSE {e:.5} over {rmse_bound}");
        assert!(m <= misclassified_bound, "{name}: misclassified {:.4} % over {:.4} %", 100.0 * m, 100.0 * misclassified_bound);
    }
}

/// Builds light_map with `pairs` on `r`, renders a frame, and returns S_l of light 0 and what
/// its build did (`light_map/bake` or `light_map/cache_load`).
fn render_timed(r: &penumbra::Renderer<'_>, pairs: &[(&str, &str)]) -> (Vec<f32>, Vec<String>) {
    let mut technique = penumbra::build_technique("light_map", &common::sets(pairs), r).unwrap();
    let labels = technique.setup_timings().into_iter().map(|(label, _)| label).collect();
    let frame = r.render(&mut technique).unwrap();
    (r.read_images(frame).unwrap().visibility.swap_remove(0), labels)
}

#[test]
fn a_second_render_loads_the_bake_and_a_moved_light_or_a_corrupt_file_bakes_again() {
    let gpu = GpuContext::new().unwrap();
    let dir = std::env::temp_dir().join(format!("penumbra-light-map-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cache = dir.to_str().unwrap();
    let pairs = [("texels_per_metre", "8"), ("cache", cache)];
    let scene = common::scenes::by_name("plane-sphere").unwrap();
    let (first, labels) = render_timed(&renderer(&gpu, &scene, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/bake".to_string()), "{labels:?}");
    // From another camera (another renderer, another size): the same atlas, loaded.
    let mut other_view = scene.clone();
    other_view.cameras[0] = penumbra_scene::Camera::look_at("other", glam::Vec3::new(6.0, 3.0, 4.0), glam::Vec3::ZERO, glam::Vec3::Y, scene.cameras[0].projection.clone());
    let (_, labels) = render_timed(&renderer(&gpu, &other_view, Frame::square(64, 3)), &pairs);
    assert!(labels.contains(&"light_map/cache_load".to_string()), "the second render baked again: {labels:?}");
    let (again, labels) = render_timed(&renderer(&gpu, &scene, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/cache_load".to_string()), "{labels:?}");
    assert_eq!(first, again, "the loaded atlas renders what the baked one did");
    // A moved light misses.
    let mut moved = scene.clone();
    if let penumbra_scene::LightKind::Point { ws_position, .. } = &mut moved.lights[0].kind {
        *ws_position += glam::Vec3::new(0.5, 0.0, 0.0);
    }
    let (_, labels) = render_timed(&renderer(&gpu, &moved, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/bake".to_string()), "a moved light hit the cache: {labels:?}");
    // A corrupt file: a warning and a rebake.
    for entry in std::fs::read_dir(&dir).unwrap() {
        std::fs::write(entry.unwrap().path(), b"not an EXR").unwrap();
    }
    let (rebaked, labels) = render_timed(&renderer(&gpu, &scene, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/bake".to_string()), "{labels:?}");
    assert_eq!(first, rebaked);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_debug_aovs_show_the_atlas_and_a_density_that_doubles_with_it() {
    let gpu = GpuContext::new().unwrap();
    let scene = common::scenes::by_name("plane-sphere").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(96, 3));
    let mut densities = Vec::new();
    for d in ["8", "16"] {
        let mut technique = penumbra::build_technique("light_map", &common::sets(&[("texels_per_metre", d), ("cache", "off")]), &r).unwrap();
        let frame = r.render(&mut technique).unwrap();
        let aovs = r.debug_aovs(&mut technique, &["light_map", "texel_density"]).unwrap();
        let images = r.read_images(frame).unwrap();
        let atlas = aovs.iter().find(|a| a.name == "light_map").unwrap();
        let (w, h) = atlas.size.expect("the atlas has its own size");
        let charts = &atlas.channels.iter().find(|(n, _)| n == "charts").unwrap().1;
        assert_eq!(charts.len(), (w * h) as usize);
        let borders = charts.iter().filter(|&&c| c > 0.5).count();
        assert!(borders > 100 && borders < charts.len() / 2, "{borders} border texels of {}", charts.len());
        let density = &aovs.iter().find(|a| a.name == "texel_density").unwrap().channels[0].1;
        let surface: Vec<f32> = (0..density.len()).filter(|&i| images.ws_position[i].is_some()).map(|i| density[i]).collect();
        assert!(surface.iter().all(|&x| x > 0.0), "a surface pixel without a density");
        densities.push(surface.iter().map(|&x| x as f64).sum::<f64>() / surface.len() as f64);
    }
    let ratio = densities[1] / densities[0];
    eprintln!("texel_density: mean {:.3} and {:.3} texels per pixel at 8 and 16 texels/m (× {ratio:.3})", densities[0], densities[1]);
    assert!((ratio - 2.0).abs() < 0.05, "doubling texels_per_metre should double the density: × {ratio}");
}
