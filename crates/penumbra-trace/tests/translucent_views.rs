//! What cameras and bounce rays see of translucent (BLEND) and cut-out (MASK) surfaces: traced
//! mode composites a translucent sheet over the ground, α · L_sheet + (1 − α) · L_ground, with
//! S_l and the AOVs at the ground; a cut-out's holes are seen through; a bounce through a
//! translucent sheet is the same mixture in expectation.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use penumbra_scene::radiometry::{lambertian_radiance, punctual_irradiance};
use penumbra_scene::shapes;
use penumbra_scene::terminator::Terminator;
use penumbra_scene::texture::srgb_to_linear_table;
use penumbra_scene::{AlphaMode, Camera, Filter, Image, LightKind, Material, Projection, Scene, Wrap};
use penumbra_trace::indirect::{IndirectSettings, gbuffer_indirect};
use penumbra_trace::{PixelCamera, ReferenceScene, ReferenceSettings, ShadingPoint, TracedImage, TracedSettings, render_traced};
use std::sync::atomic::AtomicBool;

/// 16² pixels looking straight down from y = 5 at [−0.75, 0.75]², orthographic, near plane 0.1.
fn top_view(reference: &ReferenceScene) -> TracedImage {
    let camera = Camera::look_at("top", Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, -Vec3::Z, Projection::Orthographic { xmag: 0.75, ymag: 0.75, znear: 0.1, zfar: 10.0 });
    let settings = TracedSettings { spp: 1, reference: ReferenceSettings { light_samples: 1, seed: 0 }, terminator: Terminator::Raw, ambient_occlusion: None };
    render_traced(reference, &PixelCamera::from_camera(&camera, 16, 16), &settings, &no_progress, &AtomicBool::new(false)).expect("not cancelled")
}

/// A white ground under a sun from +x at 45°, ambient 0.1.
fn lit_ground() -> Scene {
    let sun = LightKind::Directional { ws_direction: Vec3::new(-1.0, -1.0, 0.0).normalize(), irradiance: Vec3::splat(3.0) };
    let mut s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 4.0)], vec![sun]);
    s.materials[0].base_color = Vec3::ONE;
    s.ambient = Vec3::splat(0.1);
    s
}

#[test]
fn traced_mode_composites_a_blend_sheet_over_the_lit_ground() {
    let mut s = lit_ground();
    // A textured sheet: ρ = factor × the texel's decoded sRGB, α = factor alpha × texel alpha.
    s.images.push(Image::new("tint", 1, 1, vec![188, 188, 188, 128]));
    let texture = penumbra_scene::TextureRef::new(0, penumbra_scene::Sampler { mag_filter: Filter::Nearest, ..Default::default() });
    let sheet = Material { base_color: Vec3::new(0.5, 0.6, 0.7), emission: Vec3::new(0.05, 0.0, 0.0), base_color_texture: Some(texture), ..alpha_material(AlphaMode::Blend, 0.5) };
    let m = add_material(&mut s, sheet.clone());
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let image = top_view(&reference);
    let alpha = 0.5 * 128.0 / 255.0;
    let rho_sheet = sheet.base_color * srgb_to_linear_table()[188];
    let e = |n: Vec3| punctual_irradiance(&s.lights[0].kind, Vec3::ZERO, n).expect("a sun");
    let l_sheet = sheet.emission + rho_sheet * s.ambient + lambertian_radiance(rho_sheet, e(Vec3::Y));
    let (mut lit, mut shaded) = (0, 0);
    for i in 0..image.radiance.len() {
        let p = image.ws_position[i];
        // The sun's ray from the ground leaves along (1, 1, 0): it crosses the sheet where x < 0.
        let s_ground = if p.x < 0.0 { 1.0 - alpha } else { 1.0 };
        assert!(p.y.abs() < 1e-6 && image.ws_normal[i] == Vec3::Y, "pixel {i}: the AOVs are the ground's, {p}");
        assert!((image.depth[i] - 4.9).abs() < 1e-5, "pixel {i}: depth {} from the near plane", image.depth[i]);
        assert!((image.visibility[0][i] - s_ground).abs() < 1e-6, "pixel {i} at {p}: S = {}", image.visibility[0][i]);
        let l_ground = s.ambient + lambertian_radiance(Vec3::ONE, e(Vec3::Y) * s_ground);
        let expected = alpha * l_sheet + (1.0 - alpha) * l_ground;
        assert!((image.radiance[i] - expected).abs().max_element() < 1e-6 * expected.max_element(), "pixel {i}: {} against {expected}", image.radiance[i]);
        if s_ground == 1.0 { lit += 1 } else { shaded += 1 }
    }
    assert!(lit == 128 && shaded == 128, "{lit} pixels lit through the sheet, {shaded} in its shadow");
}

#[test]
fn traced_mode_sees_through_a_cut_outs_holes() {
    let mut s = lit_ground();
    let texture = add_texture(&mut s, alpha_image(2, 2, &[255, 0, 0, 255]), Filter::Nearest, Wrap::Repeat);
    let m = add_material(&mut s, Material { base_color_texture: Some(texture), ..alpha_material(AlphaMode::Mask, 1.0) });
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let image = top_view(&reference);
    let mut holes = 0;
    for i in 0..image.radiance.len() {
        let p = image.ws_position[i];
        let uv = Vec2::new((p.x + 1.0) / 2.0, (p.z + 1.0) / 2.0);
        // Texels (0, 0) and (1, 1) are solid: where u and v are on the same side of ½.
        let solid = (uv.x < 0.5) == (uv.y < 0.5);
        assert!((p.y - if solid { 1.0 } else { 0.0 }).abs() < 1e-6, "pixel {i} at {p}");
        holes += !solid as usize;
    }
    assert_eq!(holes, 128);
}

/// A point facing up under a translucent sheet (α, ρ_s, at y = 1) and an opaque ceiling (ρ_c,
/// y = 2, facing down), both lit from below by a sun travelling up, the point itself unlit: one
/// bounce reflects off the sheet with probability α, where the sun reaches it unattenuated,
/// and otherwise off the ceiling, which it reaches through the sheet. L = (α ρ_s + (1 − α)²
/// ρ_c) E / π, to within the 10⁻⁵ of directions that miss the sheet or see the ceiling beyond
/// it: a z-test of the mean over independent pixels.
#[test]
fn a_bounce_through_a_translucent_sheet_is_the_mixture_in_expectation() {
    let (alpha, rho_s, rho_c) = (0.25, 0.6, 0.4);
    let sun = LightKind::Directional { ws_direction: Vec3::Y, irradiance: Vec3::ONE };
    let mut s = scene(vec![shapes::quad(Vec3::new(0.0, 2.0, 0.0), Vec3::X * 1000.0, Vec3::Z * 1000.0)], vec![sun]);
    s.materials[0].base_color = Vec3::splat(rho_c);
    let m = add_material(&mut s, Material { base_color: Vec3::splat(rho_s), ..alpha_material(AlphaMode::Blend, alpha) });
    add_sheet(&mut s, Vec3::new(-500.0, 1.0, -500.0), 1000.0, m);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let pixels = 6000;
    let points = vec![Some(ShadingPoint::at(Vec3::ZERO, Vec3::Y)); pixels];
    let indirect = IndirectSettings::new(1, 1);
    let settings = ReferenceSettings { light_samples: 1, seed: 9 };
    let radiance = gbuffer_indirect(&reference, &points, &vec![Vec3::ONE; pixels], &indirect, &settings, Terminator::Raw, &no_progress, &AtomicBool::new(false)).expect("not cancelled");
    let values: Vec<f64> = radiance.iter().map(|l| l.x as f64).collect();
    let (mean, se) = mean_and_standard_error(&values);
    let expected = (alpha * rho_s + (1.0 - alpha) * (1.0 - alpha) * rho_c) as f64 / std::f64::consts::PI;
    let z = (mean - expected) / se;
    assert!(z.abs() < 5.0, "mean {mean} ± {se} against {expected} (z = {z:.2})");
    // Both branches were taken.
    let sheet = rho_s as f64 / std::f64::consts::PI;
    assert!(values.iter().any(|&v| (v - sheet).abs() < 1e-6) && values.iter().any(|&v| v > 0.0 && (v - sheet).abs() > 1e-3));
}
