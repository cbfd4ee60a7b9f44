//! The `reference` technique inside the frame: it must agree with the closed-form shading where
//! nothing is occluded, and its two modes must agree with each other on hard shadows.

mod common;

use common::{Frame, render};
use glam::Vec3;
use penumbra::FrameImages;
use penumbra_gpu::GpuContext;
use penumbra_scene::{Scene, builtin};

/// `area-light` with its occluders removed: only the ground and the emitter remain, so every
/// light is fully visible wherever it is above the horizon.
fn unoccluded_area_light() -> Scene {
    let mut scene = builtin::by_name("area-light").unwrap();
    let penumbra_scene::LightKind::Area(ref area) = scene.lights[0].kind else { panic!("area-light has an area light") };
    let keep = [0, area.mesh];
    let mut meshes = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate() {
        if keep.contains(&i) {
            meshes.push(mesh.clone());
        }
    }
    let emitter_index = meshes.len() - 1;
    scene.meshes = meshes;
    if let penumbra_scene::LightKind::Area(ref mut area) = scene.lights[0].kind {
        area.mesh = emitter_index;
    }
    penumbra_scene::validate::validate(scene).unwrap()
}

#[test]
fn unoccluded_reference_equals_none_within_sampling_noise() {
    let gpu = GpuContext::new().unwrap();
    let scene = unoccluded_area_light();
    let none = render(&gpu, &scene, Frame::square(64, 7), "none", &[]);
    let reference = render(&gpu, &scene, Frame::square(64, 7), "reference", &[("light_samples", "64")]);
    // S_l: nothing occludes, so the reference sees all of the light wherever `none` does.
    assert_eq!(none.visibility, reference.visibility, "unoccluded S_l must be exactly 1 (or 0 below the horizon)");
    // Radiance: the Monte Carlo estimate is unbiased, so the mean relative difference over the
    // lit ground pixels must be within a few standard errors of zero, and no pixel far off.
    let diffs: Vec<f64> = none
        .radiance
        .iter()
        .zip(&reference.radiance)
        .zip(&none.ws_position)
        .filter(|((n, _), p)| p.is_some_and(|p| p.y.abs() < 1e-4) && n.x > 1e-3)
        .map(|((n, r), _)| ((r.x - n.x) / n.x) as f64)
        .collect();
    assert!(diffs.len() > 1000, "only {} ground pixels", diffs.len());
    let count = diffs.len() as f64;
    let mean = diffs.iter().sum::<f64>() / count;
    let sd = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (count - 1.0)).sqrt();
    let z = mean / (sd / count.sqrt());
    eprintln!("{} pixels: mean relative difference {mean:.2e}, sd {sd:.2e}, z = {z:.2}", diffs.len());
    assert!(z.abs() < 4.0, "the reference's radiance is biased against the closed form: z = {z:.2}");
    let worst = diffs.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    assert!(worst < 0.05, "a pixel is {:.1} % off the closed form", worst * 100.0);
}

/// Pixels whose 3×3 neighbourhood holds a shadow edge or a depth discontinuity.
fn near_an_edge(images: &FrameImages, visibility: &[f32], x: u32, y: u32) -> bool {
    let i = images.pixel_index(x, y);
    for dy in -1i32..=1 {
        for dx in -1i32..=1 {
            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
            if nx < 0 || ny < 0 || nx >= images.width as i32 || ny >= images.height as i32 {
                continue;
            }
            let j = images.pixel_index(nx as u32, ny as u32);
            let depth_jump = (images.depth[i] - images.depth[j]).abs() > 0.05 * images.depth[i].min(images.depth[j]);
            let both_background = !images.depth[i].is_finite() && !images.depth[j].is_finite();
            if visibility[i] != visibility[j] || (depth_jump && !both_background) {
                return true;
            }
        }
    }
    false
}

#[test]
fn traced_and_gbuffer_points_agree_on_hard_shadows_away_from_edges() {
    let gpu = GpuContext::new().unwrap();
    for name in ["plane-sphere", "spot-room"] {
        let scene = builtin::by_name(name).unwrap();
        let gbuffer = render(&gpu, &scene, Frame::square(96, 7), "reference", &[]);
        let traced = render(&gpu, &scene, Frame::square(96, 7), "reference", &[("points", "traced")]);
        let (s_g, s_t) = (&gbuffer.visibility[0], &traced.visibility[0]);
        let mut disagree = 0;
        for y in 0..gbuffer.height {
            for x in 0..gbuffer.width {
                let i = gbuffer.pixel_index(x, y);
                if s_g[i] != s_t[i] && !near_an_edge(&gbuffer, s_g, x, y) {
                    disagree += 1;
                }
            }
        }
        // Rasterised and traced surface points differ by float rounding only, so away from
        // edges the hard visibility must be identical.
        assert_eq!(disagree, 0, "{name}: {disagree} pixels away from edges disagree");
        let lit_t = s_t.iter().filter(|s| **s == 1.0).count();
        let lit_g = s_g.iter().filter(|s| **s == 1.0).count();
        assert!(lit_t.abs_diff(lit_g) < lit_g / 50, "{name}: lit pixels {lit_g} (gbuffer) vs {lit_t} (traced)");
        let depth_ok = gbuffer.depth.iter().zip(&traced.depth).filter(|(a, b)| (*a - *b).abs() <= 1e-3 * a.abs().max(1.0) || a == b).count();
        assert!(depth_ok as f32 > 0.97 * gbuffer.depth.len() as f32, "{name}: traced depth disagrees with the G-buffer's");
    }
}

#[test]
fn reference_radiance_is_black_in_the_background_and_unshadowed_points_match_none() {
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("plane-sphere").unwrap();
    let none = render(&gpu, &scene, Frame::square(64, 7), "none", &[]);
    let reference = render(&gpu, &scene, Frame::square(64, 7), "reference", &[]);
    for i in 0..none.radiance.len() {
        match none.ws_position[i] {
            None => assert_eq!(reference.radiance[i], Vec3::ZERO),
            // A lit point under a point light: the same closed form, so equal up to rounding.
            Some(_) if reference.visibility[0][i] == 1.0 => {
                let (a, b) = (none.radiance[i], reference.radiance[i]);
                assert!((a - b).abs().max_element() <= 1e-4 * a.max_element().max(1e-3), "pixel {i}: none {a} reference {b}");
            }
            Some(_) => assert!(reference.radiance[i].max_element() <= none.radiance[i].max_element()),
        }
    }
}

/// Issue 12, part 1: the frame shades S_l · E_l with the closed-form unshadowed irradiance, so
/// S_l must be shadowed over unshadowed irradiance for that to reproduce the traced radiance.
/// In the penumbrae of `area-light` and `cornell` (one light, ambient 0) the frame's shading of
/// the reference's own S_l (`none`'s radiance times S_l) must equal the reference's unbiased
/// radiance within 0.5 % on average; the visible area fraction (the old S_l, the
/// `visible_area` AOV) must not, or the scenes would not tell the definitions apart.
#[test]
fn shading_the_reference_s_l_reproduces_its_radiance_in_penumbrae() {
    let gpu = GpuContext::new().unwrap();
    for (name, old_error_at_least) in [("area-light", 0.03), ("cornell", 0.01)] {
        let scene = builtin::by_name(name).unwrap();
        assert_eq!((scene.lights.len(), scene.ambient), (1, Vec3::ZERO), "{name}: one light and no ambient");
        let renderer = common::renderer(&gpu, &scene, Frame::square(256, 3));
        let none = common::render_on(&renderer, "none", &[]);
        let mut reference = penumbra::build_technique("reference", &common::sets(&[("light_samples", "1024")]), &renderer).unwrap();
        let frame = renderer.render(&mut reference).unwrap();
        let area = renderer.debug_aovs(&mut reference, &["visible_area"]).unwrap().remove(0).channels.remove(0).1;
        let traced = renderer.read_images(frame).unwrap();
        let s = &traced.visibility[0];
        let penumbra: Vec<usize> = (0..s.len())
            .filter(|&i| s[i] > 0.02 && s[i] < 0.98 && traced.radiance[i].x > 1e-4 && none.radiance[i].x > 1e-4)
            .collect();
        assert!(penumbra.len() > 500, "{name}: only {} penumbra pixels", penumbra.len());
        let mean_relative = |fraction: &[f32]| {
            penumbra.iter().map(|&i| (fraction[i] * none.radiance[i].x / traced.radiance[i].x - 1.0) as f64).sum::<f64>() / penumbra.len() as f64
        };
        let (ratio, old) = (mean_relative(s), mean_relative(&area));
        eprintln!("{name}: {} penumbra pixels; shaded S_l off by {:+.3} %, shaded visible area by {:+.2} %", penumbra.len(), 100.0 * ratio, 100.0 * old);
        assert!(ratio.abs() < 0.005, "{name}: shading S_l is {:+.2} % off the reference radiance", 100.0 * ratio);
        assert!(old.abs() > old_error_at_least, "{name}: the area fraction shades within {:.2} %: the test cannot tell", 100.0 * old);
    }
}
