//! Shadow rays through translucent (BLEND) and cut-out (MASK) casters against closed forms:
//! S = T exactly under a sun, the product under stacked sheets, a cut-out's texel pattern, the
//! bilinear alpha and the cutoff contour of a filtered texture, texture transforms and wrap
//! modes, an area light behind a sheet, the tie-break on shared edges, and opaque scenes
//! answering as before.

mod common;

use common::*;
use glam::{Affine2, Mat2, Vec2, Vec3};
use penumbra_scene::radiometry::punctual_irradiance;
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{AlphaMode, AreaShape, Filter, LightKind, Material, Scene, Wrap, builtin};
use penumbra_trace::{Casters, PixelCamera, ReferenceScene, ReferenceSettings, ShadingPoint, TracedSettings, gbuffer_lighting, render_traced};
use std::sync::atomic::AtomicBool;

/// Dyadic, so that 1 − A and products of such factors are exact in f32.
const A: f32 = 0.375;

fn sun(direction: Vec3) -> LightKind {
    LightKind::Directional { ws_direction: direction.normalize(), irradiance: Vec3::splat(2.0) }
}

/// A 4 m ground square at y = 0 under `light`.
fn ground_under(light: LightKind) -> Scene {
    scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 4.0)], vec![light])
}

/// Ground points facing up on an n × n grid over [−r, r]².
fn grid(n: usize, r: f32) -> Vec<(Vec3, Vec3)> {
    let at = |i: usize| -r + 2.0 * r * i as f32 / (n - 1) as f32;
    (0..n * n).map(|k| (Vec3::new(at(k % n), 0.0, at(k / n)), Vec3::Y)).collect()
}

/// Where the ray from `p` toward a sun travelling along `direction` crosses the plane y = h.
fn crossing(p: Vec3, direction: Vec3, h: f32) -> Vec3 {
    let up = -direction.normalize();
    p + up * ((h - p.y) / up.y)
}

/// A sheet's texture coordinates at a point of it (`add_sheet` over [−1, 1]²).
fn sheet_uv(p: Vec3) -> Vec2 {
    Vec2::new((p.x + 1.0) / 2.0, (p.z + 1.0) / 2.0)
}

/// A textured material of `mode` with `alpha_cutoff` 0.5.
fn textured(mode: AlphaMode, alpha: f32, texture: penumbra_scene::TextureRef) -> Material {
    Material { base_color_texture: Some(texture), ..alpha_material(mode, alpha) }
}

/// The bilinear lookup of glTF's linear filter (texel centres at (i + ½) / w) with clamped
/// edges, in f64: the prediction, written apart from the lookup it checks.
fn bilinear_clamped(alphas: &[u8], w: usize, h: usize, uv: Vec2) -> f64 {
    let (x, y) = (uv.x as f64 * w as f64 - 0.5, uv.y as f64 * h as f64 - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |i: f64, j: f64| alphas[j.clamp(0.0, h as f64 - 1.0) as usize * w + i.clamp(0.0, w as f64 - 1.0) as usize] as f64 / 255.0;
    (1.0 - fx) * (1.0 - fy) * at(x0, y0) + fx * (1.0 - fy) * at(x0 + 1.0, y0) + (1.0 - fx) * fy * at(x0, y0 + 1.0) + fx * fy * at(x0 + 1.0, y0 + 1.0)
}

#[test]
fn a_uniform_blend_sheet_under_a_sun_lets_one_minus_alpha_through() {
    for direction in [-Vec3::Y, Vec3::new(0.3, -1.0, 0.2)] {
        let mut s = ground_under(sun(direction));
        let m = add_material(&mut s, alpha_material(AlphaMode::Blend, A));
        add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
        let reference = ReferenceScene::new(&s).expect("a small scene");
        // With the sun overhead the rays from (k/8, 0, −k/8) cross the sheet exactly on the
        // diagonal its two triangles share: counted once.
        let mut points = grid(33, 1.6);
        points.extend((-7..=7).map(|k| (Vec3::new(k as f32 / 8.0, 0.0, -k as f32 / 8.0), Vec3::Y)));
        let out = lighting(&reference, &points, 1, 0);
        let mut under = 0;
        for (i, &(p, n)) in points.iter().enumerate() {
            let c = crossing(p, direction, 1.0);
            let reach = c.x.abs().max(c.z.abs());
            if (reach - 1.0).abs() < 1e-3 {
                continue;
            }
            let expected = if reach < 1.0 { 1.0 - A } else { 1.0 };
            under += (reach < 1.0) as usize;
            assert_eq!((out.visibility[0][i], out.visible_area[0][i]), (expected, expected), "S at {p}, sun along {direction}");
            let unshadowed = punctual_irradiance(&s.lights[0].kind, p, n).expect("a sun");
            assert_eq!(out.irradiance[0][i], unshadowed * expected, "E at {p}");
        }
        assert!(under > 200, "{under} points under the sheet");
    }
}

#[test]
fn stacked_sheets_multiply_their_transmittances() {
    let mut s = ground_under(sun(-Vec3::Y));
    let (low, high, top) = (
        add_material(&mut s, alpha_material(AlphaMode::Blend, A)),
        add_material(&mut s, alpha_material(AlphaMode::Blend, 0.75)),
        add_material(&mut s, alpha_material(AlphaMode::Blend, 0.5)),
    );
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, low);
    add_sheet(&mut s, Vec3::new(0.0, 2.0, -1.0), 2.0, high);
    add_sheet(&mut s, Vec3::new(0.25, 3.0, 0.0), 0.5, top);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let (t_low, t_high, t_top) = (1.0 - A, 0.25, 0.5);
    let cases = [
        (Vec3::new(-0.5, 0.0, -0.5), t_low),
        (Vec3::new(0.5, 0.0, -0.5), t_low * t_high),
        (Vec3::new(0.5, 0.0, 0.25), t_low * t_high * t_top),
        (Vec3::new(1.5, 0.0, 0.25), t_high),
        (Vec3::new(2.5, 0.0, 0.25), 1.0),
    ];
    let points: Vec<(Vec3, Vec3)> = cases.iter().map(|&(p, _)| (p, Vec3::Y)).collect();
    let out = lighting(&reference, &points, 1, 0);
    for (i, (p, expected)) in cases.into_iter().enumerate() {
        assert_eq!(out.visibility[0][i], expected, "S at {p}");
    }
}

#[test]
fn a_mask_checker_casts_its_texel_pattern() {
    let mut s = ground_under(sun(-Vec3::Y));
    let alphas: Vec<u8> = (0..16).map(|i| if (i % 4 + i / 4) % 2 == 0 { 255 } else { 0 }).collect();
    let texture = add_texture(&mut s, alpha_image(4, 4, &alphas), Filter::Nearest, Wrap::Repeat);
    let m = add_material(&mut s, textured(AlphaMode::Mask, 1.0, texture));
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let mut cases = Vec::new();
    for texel in 0..16 {
        // The texel's centre and points a fifth of a texel off it.
        for (du, dv) in [(0.0, 0.0), (0.2, -0.2), (-0.2, 0.2), (0.3, 0.3)] {
            let uv = Vec2::new((texel % 4) as f32 + 0.5 + du, (texel / 4) as f32 + 0.5 + dv) / 4.0;
            let p = Vec3::new(2.0 * uv.x - 1.0, 0.0, 2.0 * uv.y - 1.0);
            cases.push((p, if alphas[texel] == 255 { 0.0 } else { 1.0 }));
        }
    }
    let points: Vec<(Vec3, Vec3)> = cases.iter().map(|&(p, _)| (p, Vec3::Y)).collect();
    let out = lighting(&reference, &points, 1, 0);
    for (i, (p, expected)) in cases.into_iter().enumerate() {
        assert_eq!(out.visibility[0][i], expected, "S at {p}");
    }
}

#[test]
fn a_receiver_in_front_of_a_translucent_caster_is_not_attenuated_by_it() {
    let mut s = ground_under(LightKind::Point { ws_position: Vec3::new(0.2, 3.0, 0.1), intensity: Vec3::ONE });
    let m = add_material(&mut s, alpha_material(AlphaMode::Blend, A));
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
    let rect = AreaShape::Rect { center: Vec3::new(0.0, 3.0, 0.0), u_half: Vec3::X * 0.5, v_half: Vec3::Z * 0.5 };
    add_area_light(&mut s, rect, Vec3::ONE, false);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    // Between the sheet and the lights, on the sheet itself (its own surface lets all through),
    // and below it.
    let points = [(Vec3::new(0.3, 2.0, 0.2), Vec3::Y), (Vec3::new(0.3, 1.0, 0.2), Vec3::Y), (Vec3::new(-0.4, 1.0, 0.5), Vec3::Y), (Vec3::new(0.3, 0.0, 0.2), Vec3::Y)];
    let out = lighting(&reference, &points, 16, 0);
    for l in 0..2 {
        assert_eq!(out.visibility[l][..3], [1.0; 3], "light {l} in front of the sheet");
        assert!((out.visibility[l][3] - (1.0 - A)).abs() < 1e-6, "light {l} behind the sheet: {}", out.visibility[l][3]);
    }
}

#[test]
fn an_area_light_wholly_behind_a_translucent_sheet_is_seen_at_one_minus_alpha() {
    let build = |sheet: bool| {
        let mut s = scene(vec![shapes::plane(Vec3::ZERO, Vec3::Y, 4.0)], vec![]);
        let rect = AreaShape::Rect { center: Vec3::new(0.3, 3.0, -0.2), u_half: Vec3::X * 0.5, v_half: Vec3::Z * 0.4 };
        add_area_light(&mut s, rect, Vec3::splat(3.0), false);
        if sheet {
            let m = add_material(&mut s, alpha_material(AlphaMode::Blend, A));
            add_sheet(&mut s, Vec3::new(-4.0, 2.0, -4.0), 8.0, m);
        }
        s
    };
    let (with, without) = (build(true), build(false));
    let points = grid(9, 2.0);
    let a = lighting(&ReferenceScene::new(&with).expect("a small scene"), &points, 64, 3);
    let b = lighting(&ReferenceScene::new(&without).expect("a small scene"), &points, 64, 3);
    let close = |x: f32, y: f32| (x - y).abs() <= 1e-5 * y.abs().max(1e-30);
    for i in 0..points.len() {
        assert_eq!((b.visibility[0][i], b.visible_area[0][i]), (1.0, 1.0), "unoccluded without the sheet");
        assert!(close(a.visibility[0][i], 1.0 - A) && close(a.visible_area[0][i], 1.0 - A), "S at {}: {} and {}", points[i].0, a.visibility[0][i], a.visible_area[0][i]);
        // The same samples (same streams, same kernels), each at T = 1 − A.
        let (e, e0) = (a.irradiance[0][i], b.irradiance[0][i]);
        assert!(e0.x > 0.0 && close(e.x, (1.0 - A) * e0.x) && close(e.z, (1.0 - A) * e0.z), "E at {}: {e} against {e0}", points[i].0);
    }
}

#[test]
fn a_linearly_filtered_blend_texture_casts_one_minus_its_bilinear_alpha() {
    let direction = Vec3::new(0.2, -1.0, 0.1);
    let mut s = ground_under(sun(direction));
    let alphas: Vec<u8> = (0..16u32).map(|i| ((i * 53 + 17) % 256) as u8).collect();
    let texture = add_texture(&mut s, alpha_image(4, 4, &alphas), Filter::Linear, Wrap::ClampToEdge);
    let factor = 0.8;
    let m = add_material(&mut s, textured(AlphaMode::Blend, factor, texture));
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let points = grid(41, 1.2);
    let out = lighting(&reference, &points, 1, 0);
    let mut checked = 0;
    for (i, &(p, _)) in points.iter().enumerate() {
        let c = crossing(p, direction, 1.0);
        if c.x.abs().max(c.z.abs()) > 0.98 {
            continue;
        }
        let expected = 1.0 - factor as f64 * bilinear_clamped(&alphas, 4, 4, sheet_uv(c));
        assert!((out.visibility[0][i] as f64 - expected).abs() < 1e-5, "S at {p}: {} against {expected}", out.visibility[0][i]);
        checked += 1;
    }
    assert!(checked > 800, "{checked} points under the sheet");
}

#[test]
fn a_mask_cutoff_between_texel_alphas_casts_the_filtered_contour() {
    let mut s = ground_under(sun(-Vec3::Y));
    let alphas = [0, 255];
    let texture = add_texture(&mut s, alpha_image(2, 1, &alphas), Filter::Linear, Wrap::ClampToEdge);
    let cutoff = 0.3;
    let m = add_material(&mut s, Material { alpha_cutoff: cutoff, ..textured(AlphaMode::Mask, 1.0, texture) });
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    // alpha(u) = 2u − ½ between the texel centres: the contour alpha = 0.3 is u = 0.4, x = −0.2.
    let xs: Vec<f32> = (0..=360).map(|k| -0.9 + 0.005 * k as f32).chain([-0.201, -0.199]).collect();
    let points: Vec<(Vec3, Vec3)> = xs.iter().flat_map(|&x| [(Vec3::new(x, 0.0, -0.3), Vec3::Y), (Vec3::new(x, 0.0, 0.6), Vec3::Y)]).collect();
    let out = lighting(&reference, &points, 1, 0);
    for (i, &(p, _)) in points.iter().enumerate() {
        let alpha = bilinear_clamped(&alphas, 2, 1, sheet_uv(p));
        if (alpha - cutoff as f64).abs() < 1e-4 {
            continue;
        }
        let expected = if alpha >= cutoff as f64 { 0.0 } else { 1.0 };
        assert_eq!(out.visibility[0][i], expected, "S at {p} (alpha {alpha})");
    }
    let at = |x: f32| out.visibility[0][xs.iter().position(|&v| v == x).expect("a sampled x") * 2];
    assert_eq!((at(-0.201), at(-0.199)), (1.0, 0.0), "the contour sits at x = −0.2");
}

/// glTF's wrap modes on texel index `i` of `n`, written apart from the lookup they check.
fn wrapped(i: i64, n: i64, wrap: Wrap) -> i64 {
    match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let period = i.rem_euclid(2 * n);
            if period < n { period } else { 2 * n - 1 - period }
        }
    }
}

#[test]
fn the_texture_transform_and_each_wrap_mode_move_the_cast_pattern() {
    // One solid texel of four, seen through a transform that stretches, shears and moves the
    // sheet's coordinates over [−0.6, 1.8] × [−0.1, 2.5]: every wrap mode folds them differently.
    let alphas = [255, 0, 0, 0];
    let (columns, offset) = ([Vec2::new(1.7, -0.3), Vec2::new(0.4, 2.1)], Vec2::new(-0.6, 0.35));
    let modes = [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat];
    let mut patterns = Vec::new();
    for (wrap_s, wrap_t) in modes.iter().flat_map(|&s| modes.iter().map(move |&t| (s, t))) {
        let mut s = ground_under(sun(-Vec3::Y));
        let mut texture = add_texture(&mut s, alpha_image(2, 2, &alphas), Filter::Nearest, wrap_s);
        texture.sampler.wrap_t = wrap_t;
        texture.transform = Affine2::from_mat2_translation(Mat2::from_cols(columns[0], columns[1]), offset);
        let m = add_material(&mut s, textured(AlphaMode::Mask, 1.0, texture));
        add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
        let reference = ReferenceScene::new(&s).expect("a small scene");
        let points = grid(41, 0.95);
        let out = lighting(&reference, &points, 1, 0);
        let mut pattern = Vec::new();
        for (i, &(p, _)) in points.iter().enumerate() {
            let uv = sheet_uv(p);
            let moved = [0, 1].map(|k| 2.0 * (columns[0][k] as f64 * uv.x as f64 + columns[1][k] as f64 * uv.y as f64 + offset[k] as f64));
            if moved.iter().any(|x| (x - x.round()).abs() < 0.01) {
                continue;
            }
            let solid = wrapped(moved[0].floor() as i64, 2, wrap_s) == 0 && wrapped(moved[1].floor() as i64, 2, wrap_t) == 0;
            assert_eq!(out.visibility[0][i], if solid { 0.0 } else { 1.0 }, "S at {p} with {wrap_s:?} × {wrap_t:?}");
            pattern.push(solid);
        }
        assert!(pattern.contains(&true) && pattern.contains(&false), "{wrap_s:?} × {wrap_t:?} casts a pattern");
        patterns.push(pattern);
    }
    for (i, a) in patterns.iter().enumerate() {
        assert!(patterns[i + 1..].iter().all(|b| a != b), "two wrap modes cast the same pattern");
    }
}

/// A square fan around (0, 1, 0): eight triangles to the square's corners and edge
/// midpoints, all dyadic, wound alike or (`alternate`) every other one the other way.
fn fan(alternate: bool) -> Geometry {
    let ring = [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (-1.0, 1.0), (-1.0, 0.0), (-1.0, -1.0), (0.0, -1.0), (1.0, -1.0)];
    let mut ws_positions = vec![Vec3::Y];
    ws_positions.extend(ring.iter().map(|&(x, z)| Vec3::new(x, 1.0, z)));
    let triangles = (0..8u32)
        .map(|k| {
            let (b, c) = (1 + k, 1 + (k + 1) % 8);
            // (b − a) × (c − a) points down for this ring order: swap to face up.
            if alternate && k % 2 == 1 { [0, b, c] } else { [0, c, b] }
        })
        .collect();
    Geometry { ws_normals: vec![Vec3::Y; 9], ws_positions, triangles }
}

#[test]
fn a_translucent_surface_counts_once_through_its_shared_edges_and_vertices() {
    for alternate in [false, true] {
        let mut s = scene(vec![], vec![]);
        let m = add_material(&mut s, alpha_material(AlphaMode::Blend, A));
        s.meshes.push(fan(alternate).into_mesh("fan", m));
        let reference = ReferenceScene::new(&s).expect("a small scene");
        let spokes = [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (-1.0, 1.0), (-1.0, 0.0), (-1.0, -1.0), (0.0, -1.0), (1.0, -1.0)];
        let mut targets = vec![Vec3::Y];
        targets.extend(spokes.iter().flat_map(|&(x, z)| (1..8).map(move |i| Vec3::new(x * i as f32 / 8.0, 1.0, z * i as f32 / 8.0))));
        for direction in [-Vec3::Y, Vec3::new(0.5, -1.0, 0.25), Vec3::new(-0.25, -1.0, 0.75), Vec3::new(1.0, -2.0, -0.5), Vec3::new(0.0, 1.0, 0.0)] {
            for &target in &targets {
                let origin = target - 2.0 * direction;
                let t = reference.occluders().transmittance(origin, direction, f32::INFINITY, None);
                assert_eq!(t, 1.0 - A, "through {target} along {direction} (alternate winding: {alternate})");
                let mut crossings = 0;
                let half = reference.bvh.transmittance(origin, direction, f32::INFINITY, |_| {
                    crossings += 1;
                    0.5
                });
                assert!(crossings >= 2 && half == 0.5, "{crossings} triangles hit through {target}, product {half}");
            }
        }
    }
}

#[test]
fn a_cut_out_cube_stays_watertight_through_the_transmittance_walk() {
    // Every texel solid but not all alike: the cube's caster is textured, not opaque.
    let mut s = scene(vec![], vec![]);
    let texture = add_texture(&mut s, alpha_image(2, 1, &[255, 254]), Filter::Nearest, Wrap::Repeat);
    let m = add_material(&mut s, textured(AlphaMode::Mask, 1.0, texture));
    let cube = shapes::cuboid(Vec3::ZERO, Vec3::ONE, glam::Quat::IDENTITY);
    let mut targets = Vec::new();
    for t in &cube.triangles {
        for k in 0..3 {
            let (a, b) = (cube.ws_positions[t[k] as usize], cube.ws_positions[t[(k + 1) % 3] as usize]);
            targets.extend((0..8).map(|i| a + (b - a) * (i as f32 / 8.0)));
        }
    }
    let mut mesh = cube.into_mesh("cube", m);
    mesh.uvs = Some(mesh.ws_positions.iter().map(|p| Vec2::new(p.x + 1.0, p.y + 1.0) * 0.5).collect());
    s.meshes.push(mesh);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    assert!(!Casters::new(&s).expect("valid").all_opaque());
    for origin in [Vec3::ZERO, Vec3::new(0.25, -0.5, 0.125)] {
        for &target in &targets {
            assert_eq!(reference.occluders().transmittance(origin, target - origin, f32::INFINITY, None), 0.0, "leak from {origin} through {target}");
        }
    }
}

/// Built-in opaque scenes answer the same through the transmittance walk as through the
/// opaque path: a fully transparent sheet (α = 0, a factor of 1 wherever it is crossed) in the
/// middle of the scene takes every shadow ray into the walk and changes no bit.
#[test]
fn opaque_scenes_answer_the_same_through_the_transmittance_walk() {
    for name in ["plane-sphere", "columns", "area-light", "cornell"] {
        let scene = builtin::by_name(name).expect("built-in");
        let reference = ReferenceScene::new(&scene).expect("a small scene");
        assert!(Casters::new(&scene).expect("valid").all_opaque(), "{name} is opaque");
        let camera = PixelCamera::from_camera(&scene.cameras[0], 40, 30);
        let settings = TracedSettings { spp: 1, reference: ReferenceSettings { light_samples: 9, seed: 2 }, terminator: penumbra_scene::terminator::Terminator::Raw, ambient_occlusion: None };
        let image = render_traced(&reference, &camera, &settings, &no_progress, &AtomicBool::new(false)).expect("not cancelled");
        let points: Vec<Option<ShadingPoint>> =
            (0..image.depth.len()).map(|i| image.depth[i].is_finite().then(|| ShadingPoint::at(image.ws_position[i], image.ws_normal[i]))).collect();
        let mut clear = scene.clone();
        let m = add_material(&mut clear, alpha_material(AlphaMode::Blend, 0.0));
        let b = scene.bounds();
        let size = 0.5 * b.extent().x.min(b.extent().z);
        add_sheet(&mut clear, b.center() - Vec3::new(0.5, 0.0, 0.5) * size, size, m);
        assert_eq!(clear.bounds(), b, "the sheet keeps the bounds, so the offsets");
        let walked = ReferenceScene::new(&clear).expect("a small scene");
        assert!(!Casters::new(&clear).expect("valid").all_opaque());
        let run = |r: &ReferenceScene| gbuffer_lighting(r, &points, &settings.reference, &no_progress, &AtomicBool::new(false)).expect("not cancelled");
        assert!(run(&reference) == run(&walked), "{name}: the walk changed S or E");
    }
}

#[test]
fn a_texture_the_scene_lacks_is_an_error_not_a_panic() {
    let mut s = ground_under(sun(-Vec3::Y));
    let mut texture = add_texture(&mut s, alpha_image(1, 1, &[128]), Filter::Nearest, Wrap::Repeat);
    texture.image = 3;
    let m = add_material(&mut s, textured(AlphaMode::Blend, 1.0, texture));
    add_sheet(&mut s, Vec3::new(-1.0, 1.0, -1.0), 2.0, m);
    assert!(ReferenceScene::new(&s).is_err());
}
