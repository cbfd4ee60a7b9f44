//! Ambient occlusion in the frame (issue 28): the AO target, the shading ρ · A · AO, the
//! reference technique's own radiance with it, and `none`'s bits. The estimator itself is tested
//! against closed forms in penumbra-trace (tests/ambient_occlusion.rs).

mod common;

use common::{Frame, renderer, sets};
use glam::Vec3;
use penumbra::{FrameImages, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::Scene;
use penumbra_trace::ambient_occlusion::{AoSettings, gbuffer_ambient_occlusion};

fn gpu() -> GpuContext {
    GpuContext::new().expect("a GPU adapter (lavapipe in CI)")
}

fn builtin(name: &str, ambient: f32) -> Scene {
    let mut scene = penumbra_scene::builtin::by_name(name).unwrap();
    scene.ambient = Vec3::splat(ambient);
    scene
}

/// One frame of `technique` under AO method `ao` with `ao.` keys `ao_sets`.
fn render(renderer: &Renderer<'_>, technique: &str, technique_sets: &[(&str, &str)], ao: &str, ao_sets: &[(&str, &str)]) -> FrameImages {
    let mut ao = renderer.build_ambient_occlusion(ao, &sets(ao_sets)).unwrap();
    let mut technique = penumbra::build_technique(technique, &sets(technique_sets), renderer).unwrap();
    let frame = renderer.render_with(&mut technique, &mut ao).unwrap();
    renderer.read_images(frame).unwrap()
}

/// `none` keeps the image's bits, and so does a method whose AO is 1 everywhere (a radius too
/// short to reach any occluder): A · 1 is A, in the shade pass and in the reference's radiance.
#[test]
fn ao_of_one_keeps_every_bit_of_the_frame() {
    let gpu = gpu();
    let scene = builtin("plane-sphere", 0.7);
    let r = renderer(&gpu, &scene, Frame::square(48, 0));
    for technique in ["none", "shadow_map", "reference", "radiosity"] {
        let pairs: &[(&str, &str)] = match technique {
            "reference" => &[("light_samples", "4")],
            "radiosity" => &[("subdivision_levels", "0"), ("tolerance", "0.02"), ("light_samples", "4")],
            _ => &[],
        };
        let before = common::render_on(&r, technique, pairs);
        let one = render(&r, technique, pairs, "reference", &[("samples", "4"), ("radius", "1e-9")]);
        assert!(one.ambient_occlusion.iter().all(|&a| a == 1.0), "{technique}: a radius of 1e-9 m sees no occluder");
        // Radiosity's display sums its solver's ambient and the sky's in another order with a
        // method (ρ (H + a + A · AO) rather than ρ (H + (a + A))): equal to rounding, not bits.
        let tolerance = if technique == "radiosity" { 1e-6 } else { 0.0 };
        let differing = |a: &FrameImages, b: &FrameImages| (0..a.radiance.len()).filter(|&i| (a.radiance[i] - b.radiance[i]).abs().max_element() > tolerance * b.radiance[i].max_element()).count();
        assert_eq!(differing(&one, &before), 0, "{technique}: AO = 1 changed the radiance beyond {tolerance} relative");
        let back = render(&r, technique, pairs, "none", &[]);
        assert!(before.radiance == back.radiance, "{technique}: back to none, the radiance's bits changed in {} pixels", differing(&back, &before));
        assert!(back.ambient_occlusion.iter().all(|&a| a == 1.0), "none's AOV is 1");
        // And a method that occludes darkens the ambient term, in every technique's shading.
        let occluded = render(&r, technique, pairs, "ray_traced", &[("samples", "16")]);
        let darker = (0..before.radiance.len()).filter(|&i| occluded.ambient_occlusion[i] < 0.9 && occluded.radiance[i].max_element() < before.radiance[i].max_element()).count();
        let occluded_pixels = occluded.ambient_occlusion.iter().filter(|&&a| a < 0.9).count();
        assert!(occluded_pixels > 50 && darker == occluded_pixels, "{technique}: {darker} of {occluded_pixels} occluded pixels darker");
    }
}

/// Under an ambient sky alone (no light: the sky counts as light), the shade pass's
/// ρ · A · AO is the reference technique's own CPU radiance from the same AO, and the AO
/// darkens where the sphere meets the ground.
#[test]
fn the_shade_pass_and_the_reference_agree_on_the_ambient_sky() {
    let gpu = gpu();
    let mut scene = builtin("plane-sphere", 2.0);
    scene.lights.clear();
    let r = renderer(&gpu, &scene, Frame::square(40, 3));
    let gpu_shaded = render(&r, "none", &[], "reference", &[("samples", "16")]);
    let cpu_shaded = render(&r, "reference", &[], "reference", &[("samples", "16")]);
    assert_eq!(gpu_shaded.ambient_occlusion, cpu_shaded.ambient_occlusion, "one method, one seed, one AO");
    let mut darkest: f32 = 1.0;
    for i in 0..gpu_shaded.radiance.len() {
        let (g, c) = (gpu_shaded.radiance[i], cpu_shaded.radiance[i]);
        assert!((g - c).abs().max_element() <= 1e-6 * (1.0 + c.max_element()), "pixel {i}: shade {g} against reference {c}");
        if gpu_shaded.ws_position[i].is_some() {
            darkest = darkest.min(gpu_shaded.ambient_occlusion[i]);
        } else {
            assert_eq!(gpu_shaded.ambient_occlusion[i], 1.0, "the background's AO is 1");
        }
    }
    assert!(darkest < 0.5, "the contact between the sphere and the ground is occluded: min AO {darkest}");
}

/// The AOV is the tracer's estimate at the G-buffer's points, exactly, with the frame's seed;
/// translucent layers (foliage's) leave the opaque frame's AO in place.
#[test]
fn the_aov_is_the_tracer_s_ao_at_the_gbuffer_points() {
    let gpu = gpu();
    for name in ["columns", "foliage"] {
        let scene = builtin(name, 1.0);
        let r = renderer(&gpu, &scene, Frame::square(32, 5));
        let frame = render(&r, "none", &[], "reference", &[("samples", "9"), ("radius", "2.5")]);
        let reference = penumbra_trace::ReferenceScene::new(&scene).unwrap();
        let mut technique = penumbra::build_technique("reference", &sets(&[("light_samples", "1")]), &r).unwrap();
        r.render(&mut technique).unwrap();
        // The G-buffer's points as the frame's reference method reads them.
        let points = penumbra::ambient_occlusion::gbuffer_points(&penumbra::frame::CpuGbuffer::read(r.gpu, &r.targets).unwrap());
        let settings = AoSettings { samples: 9, radius: 2.5, seed: 5 };
        let expected = gbuffer_ambient_occlusion(&reference, &points, &settings, &|_| {}, &Default::default()).unwrap();
        assert_eq!(frame.ambient_occlusion, expected, "{name}");
    }
}

/// The reference with `points=traced` traces AO at its own surfaces: at one sample per pixel
/// those are the G-buffer's, so its AOV is close to the G-buffer method's (other streams).
#[test]
fn traced_mode_traces_ao_at_its_own_surfaces() {
    let gpu = gpu();
    let scene = builtin("columns", 1.0);
    let r = renderer(&gpu, &scene, Frame::square(32, 1));
    let gbuffer = render(&r, "none", &[], "reference", &[("samples", "64")]);
    let traced = render(&r, "reference", &[("points", "traced"), ("light_samples", "1")], "reference", &[("samples", "64")]);
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..gbuffer.ambient_occlusion.len() {
        if gbuffer.ws_position[i].is_some() && traced.ws_position[i].is_some() {
            sum += (gbuffer.ambient_occlusion[i] - traced.ambient_occlusion[i]).abs();
            n += 1;
        }
    }
    let mean = sum / n as f32;
    assert!(n > 100 && mean < 0.05, "mean |AO difference| {mean} over {n} pixels");
    assert!(traced.ambient_occlusion.iter().any(|&a| a < 0.9), "traced mode computed AO");
}

/// `ray_traced` traces the reference's rays: at the same samples and seed its AO is the
/// reference's but for the few rays whose direction the GPU's sin and cos move across an edge
/// (through cut-outs and translucent surfaces too, foliage); more samples lower its error
/// against a 1 024-sample truth, and the bilateral filter lowers it at few samples.
#[test]
fn ray_traced_ao_traces_the_reference_s_rays() {
    let gpu = gpu();
    for (name, n) in [("columns", 16), ("foliage", 9), ("cornell", 64)] {
        let scene = builtin(name, 1.0);
        let r = renderer(&gpu, &scene, Frame::square(48, 7));
        let samples = n.to_string();
        let cpu = render(&r, "none", &[], "reference", &[("samples", &samples), ("radius", "3")]);
        let gpu_ao = render(&r, "none", &[], "ray_traced", &[("samples", &samples), ("radius", "3")]);
        let off = (0..cpu.ambient_occlusion.len()).filter(|&i| (cpu.ambient_occlusion[i] - gpu_ao.ambient_occlusion[i]).abs() > 1.01 / n as f32).count();
        let occluded = cpu.ambient_occlusion.iter().filter(|&&a| a < 1.0).count();
        let close = (0..cpu.ambient_occlusion.len()).filter(|&i| (cpu.ambient_occlusion[i] - gpu_ao.ambient_occlusion[i]).abs() <= 1e-5).count();
        eprintln!("{name}: {occluded} occluded, {off} off, {close} close of {}", cpu.ambient_occlusion.len());
        assert!(occluded > 150, "{name}: only {occluded} occluded pixels: the comparison would prove little");
        assert!(off as f32 <= 0.001 * cpu.ambient_occlusion.len() as f32, "{name}: {off} pixels off by more than one sample's 1/{n}");
        assert!(close as f32 >= 0.995 * cpu.ambient_occlusion.len() as f32, "{name}: only {close} pixels agree to 1e-5");
    }
    let scene = builtin("columns", 1.0);
    let r = renderer(&gpu, &scene, Frame::square(48, 2));
    let truth = render(&r, "none", &[], "reference", &[("samples", "1024"), ("radius", "3")]).ambient_occlusion;
    let rmse = |ao: &[f32]| (ao.iter().zip(&truth).map(|(a, t)| (a - t) * (a - t)).sum::<f32>() / truth.len() as f32).sqrt();
    let at = |samples: &str, denoise: &str| rmse(&render(&r, "none", &[], "ray_traced", &[("samples", samples), ("radius", "3"), ("denoise", denoise)]).ambient_occlusion);
    let (four, sixty_four, filtered) = (at("4", "none"), at("64", "none"), at("4", "bilateral"));
    eprintln!("RMSE 4: {four}, 64: {sixty_four}, 4 filtered: {filtered}");
    assert!(sixty_four < 0.5 * four, "RMSE at 64 samples {sixty_four} against {four} at 4");
    assert!(filtered < 0.8 * four, "the filter: RMSE {filtered} against {four}");
}

/// One row of ao_bounds.txt.
struct Bound {
    scene: String,
    method: String,
    sets: Vec<(String, String)>,
    rmse: f32,
}

fn bounds() -> Vec<Bound> {
    include_str!("ao_bounds.txt")
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|line| {
            let words: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(words.len(), 5, "ao_bounds.txt: '{line}' is not scene method sets rmse measured");
            let sets = if words[2] == "-" { Vec::new() } else { words[2].split(',').map(|kv| penumbra::params::split_assignment(kv).unwrap()).collect() };
            Bound { scene: words[0].into(), method: words[1].into(), sets, rmse: words[3].parse().unwrap() }
        })
        .collect()
}

/// RMSE of `ao` against `truth` over the surface pixels of `frame`.
fn rmse(ao: &[f32], truth: &[f32], frame: &FrameImages) -> f32 {
    let foreground: Vec<usize> = (0..ao.len()).filter(|&i| frame.ws_position[i].is_some()).collect();
    (foreground.iter().map(|&i| (ao[i] - truth[i]).powi(2)).sum::<f32>() / foreground.len() as f32).sqrt()
}

/// Every method of ao_bounds.txt against the reference at the same radius; GTAO beats SSAO on
/// every scene, as the issue asks; every method gives an open plane's far points AO ≈ 1.
#[test]
fn methods_are_within_their_bounds_of_the_reference() {
    let gpu = gpu();
    let rows = bounds();
    let mut scenes: Vec<&str> = rows.iter().map(|b| b.scene.as_str()).collect();
    scenes.dedup();
    let mut failures = Vec::new();
    for name in scenes {
        let scene = builtin(name, 1.0);
        let r = renderer(&gpu, &scene, Frame::square(96, 0));
        let truth = render(&r, "none", &[], "reference", &[("samples", "256"), ("radius", "0.5")]);
        let mut measured = std::collections::BTreeMap::new();
        for row in rows.iter().filter(|b| b.scene == name) {
            let mut sets = row.sets.clone();
            sets.push(("radius".into(), "0.5".into()));
            let mut ao = r.build_ambient_occlusion(&row.method, &sets).unwrap();
            let mut none = penumbra::build_technique("none", &[], &r).unwrap();
            let frame = r.read_images(r.render_with(&mut none, &mut ao).unwrap()).unwrap();
            let error = rmse(&frame.ambient_occlusion, &truth.ambient_occlusion, &truth);
            let label = format!("{name} {} {:?}", row.method, row.sets);
            eprintln!("{label}: RMSE {error:.4} (bound {})", row.rmse);
            if !(error <= row.rmse) {
                failures.push(format!("{label}: RMSE {error:.4} over {}", row.rmse));
            }
            if row.sets.is_empty() {
                measured.insert(row.method.clone(), error);
            }
        }
        if let (Some(gtao), Some(ssao)) = (measured.get("gtao"), measured.get("ssao")) {
            assert!(gtao < ssao, "{name}: gtao's RMSE {gtao} does not beat ssao's {ssao}");
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// An open plane sees the whole sky: every method gives AO ≈ 1 on a ground plane alone (the
/// screen-space ones up to their noise, which the filter averages).
#[test]
fn an_open_plane_is_unoccluded_for_every_method() {
    let gpu = gpu();
    let mut scene = builtin("plane-sphere", 1.0);
    let ground = scene.meshes.iter().position(|m| m.name.contains("ground") || m.name.contains("plane")).expect("plane-sphere has a ground");
    scene.meshes = vec![scene.meshes[ground].clone()];
    let r = renderer(&gpu, &scene, Frame::square(64, 0));
    for method in penumbra::ambient_occlusion::AO_REGISTRY.iter().map(|m| m.name) {
        let sets: &[(&str, &str)] = if method == "none" { &[] } else { &[("radius", "0.5")] };
        let frame = render(&r, "none", &[], method, sets);
        let surface: Vec<f32> = (0..frame.ambient_occlusion.len()).filter(|&i| frame.ws_position[i].is_some()).map(|i| frame.ambient_occlusion[i]).collect();
        assert!(surface.len() > 1000, "the plane fills the frame");
        let mean = surface.iter().sum::<f32>() / surface.len() as f32;
        let lowest = surface.iter().copied().fold(1.0, f32::min);
        assert!(mean >= 0.995 && lowest >= 0.95, "{method}: mean AO {mean}, lowest {lowest} on an open plane");
    }
}
