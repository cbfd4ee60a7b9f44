//! `layered_attenuation` against the reference (issue 12, part 3): its error against the
//! converged reference falls as the samples grow; against the reference traced to the same
//! fixed points (`light_points=N`) it differs by the map's resolution only; no receiver on
//! `area-light` and `cornell` misses its layer; and the map is built once, reused per frame.

mod common;

use common::{Frame, differing, foreground, render_on, renderer, rmse};
use penumbra::Renderer;
use penumbra_gpu::GpuContext;

/// Per scene, at 128² and seed 3 with the defaults (size=512, layers=4): S_l RMSE and
/// misclassified bounds against the 1 024-sample reference at N = 4, 16, 64, about 1.25 × what
/// lavapipe measures (at least 2 pixels for the misclassified fraction).
const CONVERGENCE: &[(&str, [f64; 3], [f64; 3])] = &[
    // scene, RMSE at N = 4, 16, 64; misclassified at N = 4, 16, 64
    // lavapipe: RMSE 0.0816, 0.0590, 0.0362; misclassified 0.518, 0.272, 0.059 %
    ("area-light", [0.102, 0.0738, 0.0453], [0.0065, 0.0034, 0.0009]),
    // lavapipe: RMSE 0.0379, 0.0254, 0.0244; misclassified 0.013, 0, 0 %
    ("cornell", [0.0474, 0.0318, 0.0305], [0.0003, 0.00015, 0.00015]),
];

#[test]
fn the_error_falls_as_the_samples_grow() {
    let gpu = GpuContext::new().unwrap();
    for &(scene_name, rmse_bounds, misclassified_bounds) in CONVERGENCE {
        let scene = common::scenes::by_name(scene_name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let reference = render_on(&r, "reference", &[("light_samples", "1024")]);
        let mask = foreground(&reference);
        let mut errors = Vec::new();
        for (i, n) in ["4", "16", "64"].into_iter().enumerate() {
            let s = &render_on(&r, "layered_attenuation", &[("samples", n)]).visibility[0];
            let (e, m) = (rmse(s, &reference.visibility[0], &mask), common::misclassified(s, &reference.visibility[0], &mask));
            eprintln!("{scene_name} N={n}: S_l RMSE {e:.5} (bound {}), misclassified {:.4} % (bound {:.4} %)", rmse_bounds[i], 100.0 * m, 100.0 * misclassified_bounds[i]);
            assert!(e <= rmse_bounds[i], "{scene_name}: RMSE {e:.5} at N = {n} over {}", rmse_bounds[i]);
            assert!(m <= misclassified_bounds[i], "{scene_name}: {:.4} % misclassified at N = {n}", 100.0 * m);
            errors.push(e);
        }
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{scene_name}: the error does not fall with N: {errors:?}");
    }
}

/// Against the reference traced to the same 16 points: the pixels off by more than 1/N and the
/// S_l RMSE, about 1.25 × lavapipe's (area-light 4.36 %, 0.0295; cornell 2.88 %, 0.0265; a
/// sphere light, plane-sphere-ball, 2.28 %, 0.0350). What
/// remains is the map's resolution (at size=1024 the RMSE halves): the centre view's texels,
/// interpolated, and up to one sample texel of light past an occluder's edge.
const FIXED_POINTS: &[(&str, f64, f64)] = &[("area-light", 0.055, 0.037), ("cornell", 0.036, 0.033), ("plane-sphere-ball", 0.0285, 0.044)];

#[test]
fn the_map_agrees_with_the_reference_at_the_same_points() {
    let gpu = GpuContext::new().unwrap();
    for &(scene_name, off_bound, rmse_bound) in FIXED_POINTS {
        let scene = common::scenes::by_name(scene_name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let fixed = render_on(&r, "reference", &[("light_points", "16"), ("light_pattern", "stratified")]);
        let mask = foreground(&fixed);
        let s = &render_on(&r, "layered_attenuation", &[("samples", "16")]).visibility[0];
        let (off, e) = (differing(s, &fixed.visibility[0], &mask, 1.0 / 16.0), rmse(s, &fixed.visibility[0], &mask));
        eprintln!("{scene_name}: {:.3} % of pixels off by more than 1/N, RMSE {e:.5}", 100.0 * off);
        assert!(off <= off_bound, "{scene_name}: {:.3} % off by more than 1/N (bound {:.3} %)", 100.0 * off, 100.0 * off_bound);
        assert!(e <= rmse_bound, "{scene_name}: RMSE {e:.5} over {rmse_bound}");
    }
}

/// One frame's `outside_layers` AOV for light 0: (receivers that matched no layer, receivers
/// outside the centre view), and the `layers` AOV's largest count.
fn outside(r: &Renderer<'_>, sets: &[(&str, &str)]) -> (usize, usize, f32) {
    let mut technique = penumbra::build_technique("layered_attenuation", &common::sets(sets), r).unwrap();
    r.read_images(r.render(&mut technique).unwrap()).unwrap();
    let aovs = r.debug_aovs(&mut technique, &["outside_layers", "layers"]).unwrap();
    let flags = &aovs[0].channels[0].1;
    let count = |v: f32| flags.iter().filter(|&&f| f == v).count();
    (count(1.0), count(2.0), aovs[1].channels[0].1.iter().copied().fold(0.0, f32::max))
}

/// Every receiver on both scenes finds its layer; only cornell's walls within 10° of the
/// ceiling lie outside the 80° centre view (lavapipe: 882 of 15 252 surface pixels, 5.8 %,
/// bound 7 %). With one layer a texel, the floor under cornell's boxes is lost: the count must
/// see it.
#[test]
fn receivers_find_their_layers_and_the_misses_are_counted() {
    let gpu = GpuContext::new().unwrap();
    for (scene_name, outside_bound) in [("area-light", 0.0), ("cornell", 0.07)] {
        let scene = common::scenes::by_name(scene_name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let surface = foreground(&render_on(&r, "none", &[])).iter().filter(|m| **m).count() as f64;
        let (no_layer, outside_view, most_layers) = outside(&r, &[("samples", "16")]);
        eprintln!("{scene_name}: {no_layer} receivers without a layer, {outside_view} outside the view, up to {most_layers} layers a texel");
        assert_eq!(no_layer, 0, "{scene_name}: receivers without a matching layer");
        assert!(outside_view as f64 <= outside_bound * surface, "{scene_name}: {outside_view} receivers outside the centre view");
        assert!((2.0..=4.0).contains(&most_layers), "{scene_name}: up to {most_layers} layers a texel");
    }
    let scene = common::scenes::by_name("cornell").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(128, 3));
    let (no_layer, _, most_layers) = outside(&r, &[("samples", "4"), ("layers", "1")]);
    assert!(no_layer > 100 && most_layers == 1.0, "cornell with layers=1: {no_layer} receivers without a layer");
}

/// Built once: two frames of one instance are the same image and the build is reported apart
/// from them; punctual lights are shadow_map's with its defaults, pixel for pixel.
#[test]
fn the_map_is_built_once_and_punctual_lights_are_shadow_maps() {
    let gpu = GpuContext::new().unwrap();
    let scene = common::scenes::by_name("area-light").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(64, 3));
    let mut technique = penumbra::build_technique("layered_attenuation", &common::sets(&[("samples", "4")]), &r).unwrap();
    let first = r.read_images(r.render(&mut technique).unwrap()).unwrap();
    let frame = r.render(&mut technique).unwrap();
    assert!(frame.timings.iter().all(|t| !t.label.contains("build")) && frame.timings.iter().any(|t| t.label == "layered_attenuation/lookup/light0"));
    assert_eq!(first.visibility, r.read_images(frame).unwrap().visibility);
    let setup = technique.setup_timings();
    assert!(setup.iter().any(|(label, ms)| label == "layered_attenuation/build/light0" && *ms > 0.0), "{setup:?}");

    let scene = common::scenes::by_name("plane-sphere-three-lights").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(64, 3));
    assert_eq!(render_on(&r, "layered_attenuation", &[]).visibility, render_on(&r, "shadow_map", &[]).visibility);
}

/// A two-sided light gets a centre view per side: stood up and tilted (area-light-two-sided),
/// its back face lights the ground behind it, which the front view cannot see. Those receivers
/// must lie in the back view and agree with the reference at the same 16 points about as well
/// as the front's do (lavapipe: 3 160 pixels in the back view, 4.9 % off by more than 1/N).
/// The front view of this light, 70° from the horizontal, leaves the far sides of the ground
/// more than 80° off its axis: those are outside both views and taken as lit (counted).
#[test]
fn a_two_sided_light_is_looked_up_on_both_sides() {
    let gpu = GpuContext::new().unwrap();
    let scene = common::scenes::by_name("area-light-two-sided").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(128, 3));
    let fixed = render_on(&r, "reference", &[("light_points", "16"), ("light_pattern", "stratified")]);
    let mut technique = penumbra::build_technique("layered_attenuation", &common::sets(&[("samples", "16")]), &r).unwrap();
    let frame = r.render(&mut technique).unwrap();
    let outcome = r.debug_aovs(&mut technique, &["outside_layers"]).unwrap().remove(0).channels.remove(0).1;
    let images = r.read_images(frame).unwrap();
    let penumbra_scene::LightKind::Area(area) = &scene.lights[0].kind else { panic!("an area light") };
    let penumbra_scene::AreaShape::Rect { center, u_half, v_half } = area.shape else { panic!("a rect light") };
    let front = u_half.cross(v_half).normalize();
    let (s, s_ref) = (&images.visibility[0], &fixed.visibility[0]);
    let (mut back, mut off, mut soft) = (0usize, 0usize, 0usize);
    for i in 0..s.len() {
        let Some(p) = images.ws_position[i] else { continue };
        // Behind the emitter's plane and matched in a view (outcome 0): the back view's receivers.
        if (p - center).dot(front) < 0.0 && outcome[i] == 0.0 {
            back += 1;
            off += ((s[i] - s_ref[i]).abs() > 1.0 / 16.0) as usize;
            soft += (s_ref[i] > 0.05 && s_ref[i] < 0.95) as usize;
        }
    }
    eprintln!("back view: {back} receivers, {soft} in penumbra, {off} off by more than 1/N");
    assert!(back > 2000 && soft > 300, "{back} receivers behind the light in its back view, {soft} soft: the back side is not looked up");
    assert!((off as f64) <= 0.065 * back as f64, "{off} of {back} back-side receivers off by more than 1/N");
}
