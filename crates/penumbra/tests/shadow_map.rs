//! `shadow_map`'s properties against the reference tracer (points=gbuffer): no acne on lit
//! surfaces, shadows that keep touching their casters, filters that soften toward the area
//! light's true penumbra, warps that beat the uniform map, and its debug AOVs. Its bounds on
//! the misclassified fraction are rows of tests/reference_bounds.txt.

mod common;

use common::{Frame, render_on};
use glam::Vec3;
use penumbra::{FrameImages, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::{LightKind, builtin};

const FRAME: Frame = Frame::square(192, 7);

/// Misclassified fraction (|ΔS| > 0.5) and RMSE of S_l of light 0 over the pixels the light
/// reaches (`common::lit`).
fn errors(images: &FrameImages, reference: &FrameImages, unshadowed: &FrameImages) -> (f64, f64) {
    let lit = common::lit(unshadowed);
    let (s, s_ref) = (&images.visibility[0], &reference.visibility[0]);
    let (mut n, mut sq) = (0usize, 0.0f64);
    for i in (0..lit.len()).filter(|&i| lit[i]) {
        n += 1;
        sq += ((s[i] - s_ref[i]) as f64).powi(2);
    }
    (common::misclassified(s, s_ref, &lit), (sq / n as f64).sqrt())
}

/// Lit pixels whose whole 11 × 11 neighbourhood is lit in the reference and on one plane (one
/// normal): far from any shadow edge and from creases where a filter kernel reaches onto the
/// neighbouring face, so a shadow there is acne.
fn deep_in_light(reference: &FrameImages) -> Vec<usize> {
    let (w, h) = (reference.width as i32, reference.height as i32);
    let s = &reference.visibility[0];
    let mut out = Vec::new();
    for y in 5..h - 5 {
        for x in 5..w - 5 {
            let i = (y * w + x) as usize;
            let all_lit = (-5..=5).all(|dy| (-5..=5).all(|dx| {
                let j = ((y + dy) * w + x + dx) as usize;
                reference.ws_position[j].is_some() && s[j] == 1.0 && reference.ws_normal[j].dot(reference.ws_normal[i]) > 0.9999
            }));
            if all_lit {
                out.push(i);
            }
        }
    }
    out
}

#[test]
fn auto_bias_leaves_no_acne_on_any_built_in_scene() {
    let gpu = GpuContext::new().unwrap();
    for name in ["plane-sphere", "columns", "spot-room", "area-light", "cornell", "mesh-on-plane"] {
        let scene = builtin::by_name(name).unwrap();
        let renderer = common::renderer(&gpu, &scene, FRAME);
        let lit = deep_in_light(&render_on(&renderer, "reference", &[]));
        assert!(lit.len() > 2000, "{name}: only {} pixels deep in light", lit.len());
        let variants: [&[(&str, &str)]; 8] = [
            &[("size", "512")],
            &[],
            &[("filter", "pcf"), ("taps", "25")],
            &[("filter", "hardware")],
            &[("filter", "poisson")],
            &[("filter", "pcss")],
            &[("filter", "vsm"), ("size", "1024")],
            &[("filter", "esm"), ("size", "1024")],
        ];
        // The warps change the directional map only.
        let warps: &[&[(&str, &str)]] = if name == "columns" {
            &[&[("warp", "lispsm")], &[("warp", "psm")], &[("warp", "cascades")], &[("warp", "cascades"), ("filter", "pcf"), ("taps", "9")], &[("warp", "psm"), ("filter", "esm"), ("size", "1024")]]
        } else {
            &[]
        };
        // Point and area lights again with dual paraboloids instead of cubes.
        let omni = matches!(scene.lights[0].kind, LightKind::Point { .. } | LightKind::Area(_));
        let paraboloid: Vec<Vec<(&str, &str)>> = variants.iter().filter(|_| omni).map(|v| [&[("omni", "paraboloid")], *v].concat()).collect();
        for sets in variants.iter().copied().chain(warps.iter().copied()).chain(paraboloid.iter().map(Vec::as_slice)) {
            if !scene.lights[0].is_punctual() && sets.contains(&("filter", "pcss")) {
                // PCSS's penumbra estimate from an area light reaches past the 11 × 11 window;
                // it is judged by its RMSE below instead.
                continue;
            }
            let images = render_on(&renderer, "shadow_map", sets);
            let acne = lit.iter().filter(|&&i| images.visibility[0][i] < 1.0).count();
            eprintln!("{name} {sets:?}: {acne} of {} pixels deep in light are shadowed", lit.len());
            assert_eq!(acne, 0, "{name} {sets:?}: acne on {acne} lit pixels");
        }
    }
}

#[test]
fn the_box_shadow_touches_the_box() {
    // plane-sphere's box: centre (-2.5, 0.75, 0.5), half size 0.75, turned 0.5 rad about +Y.
    let (centre, half, turn) = (Vec3::new(-2.5, 0.0, 0.5), 0.75, glam::Quat::from_rotation_y(0.5));
    let gap = |p: Vec3| {
        let q = turn.inverse() * (p - centre);
        let d = glam::Vec2::new((q.x.abs() - half).max(0.0), (q.z.abs() - half).max(0.0));
        d.length()
    };
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("plane-sphere").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let reference = render_on(&renderer, "reference", &[]);
    let contact: Vec<usize> = (0..reference.ws_position.len())
        .filter(|&i| reference.ws_position[i].is_some_and(|p| p.y.abs() < 1e-4 && gap(p) > 0.0 && gap(p) < 0.08) && reference.visibility[0][i] == 0.0)
        .collect();
    assert!(contact.len() >= 15, "only {} shadowed ground pixels next to the box", contact.len());
    // plane-sphere's light is a point light: cube and dual-paraboloid maps.
    let variants: [&[(&str, &str)]; 12] = [
        &[],
        &[("size", "512")],
        &[("filter", "pcf"), ("taps", "9")],
        &[("filter", "hardware")],
        &[("filter", "vsm"), ("size", "1024")],
        &[("filter", "esm"), ("size", "1024")],
        &[("omni", "paraboloid")],
        &[("omni", "paraboloid"), ("size", "512")],
        &[("omni", "paraboloid"), ("filter", "pcf"), ("taps", "9")],
        &[("omni", "paraboloid"), ("filter", "hardware")],
        &[("omni", "paraboloid"), ("filter", "vsm"), ("size", "1024")],
        // ESM's contact leak is as wide as its blur in the world: a paraboloid texel at the box
        // spans 2.4 to 3.2 times the angle of a cube texel at the same size (1.64 mrad at 2048
        // against 1.0 to 1.4 at 1024), so the paraboloid blurs 3 texels at size 2048 (4.9 mrad)
        // for the cube's 5 at 1024 (5.1 to 6.8 mrad).
        &[("omni", "paraboloid"), ("filter", "esm"), ("size", "2048"), ("radius", "1")],
    ];
    for sets in variants {
        let images = render_on(&renderer, "shadow_map", sets);
        let detached = contact.iter().filter(|&&i| images.visibility[0][i] > 0.5).count();
        eprintln!("{sets:?}: {detached} of {} contact pixels lit", contact.len());
        assert_eq!(detached, 0, "{sets:?}: the shadow leaves the box on {detached} pixels (peter-panning)");
    }
}

#[test]
fn pcss_follows_the_area_light_penumbra_better_than_hard_and_pcf() {
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("area-light").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let reference = render_on(&renderer, "reference", &[("light_samples", "64")]);
    let unshadowed = render_on(&renderer, "none", &[]);
    let rmse = |sets: &[(&str, &str)]| errors(&render_on(&renderer, "shadow_map", sets), &reference, &unshadowed).1;
    let (hard, pcf, pcss) = (rmse(&[]), rmse(&[("filter", "pcf"), ("taps", "25")]), rmse(&[("filter", "pcss"), ("taps", "32")]));
    eprintln!("area-light S_l RMSE: hard {hard:.4}, pcf 25 {pcf:.4}, pcss 32 {pcss:.4}");
    assert!(pcss < 0.7 * hard.min(pcf), "PCSS RMSE {pcss:.4} is not well below hard {hard:.4} and PCF {pcf:.4}");
}

#[test]
fn without_any_bias_lit_surfaces_shadow_themselves() {
    // The acne test above must be able to fail: with every bias term off, the ground acnes.
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("plane-sphere").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let lit = deep_in_light(&render_on(&renderer, "reference", &[]));
    let zero = [("bias", "manual"), ("receiver_plane", "false"), ("slope_bias", "0"), ("normal_offset", "0"), ("constant_bias", "0")];
    let images = render_on(&renderer, "shadow_map", &zero);
    let acne = lit.iter().filter(|&&i| images.visibility[0][i] < 1.0).count();
    eprintln!("no bias: {acne} of {} pixels deep in light are shadowed", lit.len());
    assert!(acne > lit.len() / 20, "only {acne} of {} lit pixels acne without bias", lit.len());
}

/// The debug AOVs of one render: (name, channel per light).
fn debug_aovs(renderer: &Renderer<'_>, sets: &[(&str, &str)]) -> Vec<(String, Vec<Vec<f32>>)> {
    let mut technique = penumbra::build_technique("shadow_map", &common::sets(sets), renderer).unwrap();
    renderer.render(&mut technique).unwrap();
    let images = renderer.debug_aovs(&mut technique, &["shadow_map", "texel_density"]).unwrap();
    images.into_iter().map(|i| (i.name.to_string(), i.channels.into_iter().map(|(_, c)| c).collect())).collect()
}

/// `--set` assignments.
type Sets = &'static [(&'static str, &'static str)];

#[test]
fn debug_aovs_show_the_map_and_texel_density_doubles_with_the_size() {
    let gpu = GpuContext::new().unwrap();
    let paraboloid: Sets = &[("omni", "paraboloid")];
    let (lispsm, cascades): (Sets, Sets) = (&[("warp", "lispsm")], &[("warp", "cascades")]);
    let variants = [("columns", &[] as Sets), ("columns", lispsm), ("columns", cascades), ("plane-sphere", &[]), ("plane-sphere", paraboloid), ("spot-room", &[])];
    for (name, sets) in variants {
        let scene = builtin::by_name(name).unwrap();
        let renderer = common::renderer(&gpu, &scene, FRAME);
        let small = debug_aovs(&renderer, &[sets, &[("size", "1024")]].concat());
        let big = debug_aovs(&renderer, &[sets, &[("size", "2048")]].concat());
        assert_eq!(small.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(), ["shadow_map", "texel_density"]);
        let map = &big[0].1[0];
        let drawn = map.iter().filter(|d| **d > 0.0 && **d < 1.0).count();
        assert!(drawn > map.len() / 10 && map.iter().all(|d| (0.0..=1.0).contains(d)), "{name} {sets:?}: {drawn} drawn texels of {}", map.len());
        // Texels per pixel: the median over the surface pixels doubles with the map's side.
        let (d1, d2) = (median(&small[1].1[0]), median(&big[1].1[0]));
        eprintln!("{name} {sets:?}: median texel density {d1:.3} at 1024, {d2:.3} at 2048; {drawn} drawn map texels");
        assert!((d2 / d1 - 2.0).abs() < 0.05, "{name} {sets:?}: density ratio {}", d2 / d1);
    }
}

/// The median of the positive, finite values.
fn median(values: &[f32]) -> f32 {
    let mut v: Vec<f32> = values.iter().copied().filter(|x| *x > 0.0 && x.is_finite()).collect();
    v.sort_by(f32::total_cmp);
    v[v.len() / 2]
}

#[test]
fn warps_beat_the_uniform_map_on_columns_under_the_low_sun() {
    // `columns`: a 200 m ground seen from 1.7 m, a sun 10° up behind the viewer. The uniform
    // map spreads its texels over 130 m of visible ground, so near shadows are coarse.
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("columns").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let reference = render_on(&renderer, "reference", &[]);
    let unshadowed = render_on(&renderer, "none", &[]);
    let size = "1024";
    let measure = |warp: &str| {
        let sets = [("size", size), ("warp", warp)];
        let (wrong, rmse) = errors(&render_on(&renderer, "shadow_map", &sets), &reference, &unshadowed);
        let aovs = debug_aovs(&renderer, &sets);
        let density = median(&aovs[1].1[0]);
        eprintln!("columns warp={warp} size={size}: misclassified {:.3} %, RMSE {rmse:.4}, median texel density {density:.3}", 100.0 * wrong);
        (wrong, density)
    };
    let uniform = measure("uniform");
    for warp in ["lispsm", "psm", "cascades"] {
        let (wrong, density) = measure(warp);
        assert!(wrong < uniform.0, "{warp}: misclassified {wrong} not below uniform {}", uniform.0);
        assert!(density > uniform.1, "{warp}: texel density {density} not above uniform {}", uniform.1);
    }
}

/// 512²: the near columns' bases span a few pixels.
const COLUMNS_FRAME: Frame = Frame::square(512, 7);

#[test]
fn column_shadows_touch_the_columns_under_every_warp() {
    // columns: 0.3 m square columns centred on a 6 m grid from (−15, −15); the sun casts their
    // shadows along the ground from the base. Contact pixels: ground within 10 cm behind a
    // column and at least 5 cm inside its shadow's sides (a texel or so of the maps, so what
    // is judged is contact, not the resolution of the shadow's long edges).
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("columns").unwrap();
    let penumbra_scene::LightKind::Directional { ws_direction, .. } = scene.lights[0].kind else { panic!("columns has a sun") };
    let toward_sun = glam::Vec2::new(-ws_direction.x, -ws_direction.z).normalize();
    let side = glam::Vec2::new(-toward_sun.y, toward_sun.x);
    let half_width = 0.15 * (side.x.abs() + side.y.abs());
    let contact_point = |p: Vec3| {
        let cell = |x: f32| ((x + 15.0) / 6.0).round().clamp(0.0, 5.0) * 6.0 - 15.0;
        let q = glam::Vec2::new(p.x - cell(p.x), p.z - cell(p.z));
        let outside = glam::Vec2::new((q.x.abs() - 0.15).max(0.0), (q.y.abs() - 0.15).max(0.0)).length();
        p.y.abs() < 1e-4 && outside > 0.0 && outside < 0.1 && q.dot(toward_sun) < 0.0 && q.dot(side).abs() < half_width - 0.05
    };
    let renderer = common::renderer(&gpu, &scene, COLUMNS_FRAME);
    let reference = render_on(&renderer, "reference", &[]);
    let contact: Vec<usize> =
        (0..reference.ws_position.len()).filter(|&i| reference.ws_position[i].is_some_and(contact_point) && reference.visibility[0][i] == 0.0).collect();
    assert!(contact.len() >= 15, "only {} shadowed ground pixels next to a column", contact.len());
    let mut failures = Vec::new();
    for warp in ["uniform", "lispsm", "psm", "cascades"] {
        let images = render_on(&renderer, "shadow_map", &[("warp", warp)]);
        let detached = contact.iter().filter(|&&i| images.visibility[0][i] > 0.5).count();
        eprintln!("warp={warp}: {detached} of {} contact pixels lit", contact.len());
        if detached > 0 {
            failures.push(format!("warp={warp}: {detached} pixels"));
        }
    }
    assert!(failures.is_empty(), "the shadow leaves the columns (peter-panning): {failures:?}");
}

/// Drawing only the lit side of closed meshes (`cull_casters`, the default) leaves the depth
/// map as it is with every triangle drawn, where no slope-scaled bias pushes the two sides
/// apart, and every S_l as it is with the default bias: under a cube (point light), a spot, an
/// area light's centre cube with its emitter's plane, a sun's uniform, PSM and cascaded maps.
/// With the bias, a texel where the lit side runs at a grazing angle keeps that side's depth
/// pushed back, where a back face's, pushed less, won before.
#[test]
fn culling_closed_casters_changes_neither_the_map_nor_the_shadows() {
    let gpu = GpuContext::new().unwrap();
    let cases: [(&str, Sets); 6] = [
        ("plane-sphere", &[]),
        ("spot-room", &[("filter", "pcf"), ("taps", "9")]),
        ("area-light", &[]),
        ("columns", &[]),
        ("columns", &[("warp", "psm")]),
        ("mesh-on-plane", &[("warp", "cascades"), ("filter", "pcf"), ("taps", "9")]),
    ];
    let no_slope_bias: Sets = &[("bias", "manual"), ("slope_bias", "0")];
    let differing = |a: &[f32], b: &[f32]| a.iter().zip(b).filter(|(x, y)| (*x - *y).abs() > 1e-6).count() as f64 / a.len() as f64;
    for (name, sets) in cases {
        let scene = builtin::by_name(name).unwrap();
        let renderer = common::renderer(&gpu, &scene, FRAME);
        let map = |cull: &'static str| debug_aovs(&renderer, &[sets, no_slope_bias, &[("cull_casters", cull)]].concat()).swap_remove(0).1.swap_remove(0);
        let s_l = |cull: &'static str| render_on(&renderer, "shadow_map", &[sets, &[("cull_casters", cull)]].concat()).visibility.swap_remove(0);
        let (map_off, s_off) = (differing(&map("true"), &map("false")), differing(&s_l("true"), &s_l("false")));
        eprintln!("{name} {sets:?}, culled against every triangle: the map without slope bias differs on {:.4} % of pixels, S_l on {:.4} %", 100.0 * map_off, 100.0 * s_off);
        assert!(map_off <= 0.0002, "{name} {sets:?}: the culled map differs on {:.3} % of pixels", 100.0 * map_off);
        assert!(s_off <= 0.0002, "{name} {sets:?}: culling changed S_l on {:.3} % of pixels", 100.0 * s_off);
    }
}
