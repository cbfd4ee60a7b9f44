//! `projective_texture`'s properties on the planar-receiver scene of tests/common/scenes.rs
//! beyond its bounds against the reference tracer (rows of tests/reference_bounds.txt): error
//! falling with the texture size, objects that shadow each other but not themselves, no
//! back-projection onto receivers behind the light, and no stripes or blobs where the reference
//! has full light on the built-in scenes.

mod common;

use penumbra::frame::Terminator;
use common::scenes::{self, SceneBuilder};
use common::{Frame, render};
use glam::{Quat, Vec3};
use penumbra::FrameImages;
use penumbra_gpu::GpuContext;
use penumbra_scene::{LightKind, Scene, shapes};

/// The frame of the bounds rows.
const FRAME: Frame = Frame { width: 256, height: 192, seed: 7, terminator: Terminator::Offset };

/// The mean absolute error of light `light`'s S_l over the foreground pixels.
fn mae(technique: &FrameImages, reference: &FrameImages, light: usize) -> f64 {
    let foreground = common::foreground(reference);
    let (s, s_ref) = (&technique.visibility[light], &reference.visibility[light]);
    let pixels: Vec<usize> = (0..foreground.len()).filter(|&i| foreground[i]).collect();
    pixels.iter().map(|&i| (s[i] - s_ref[i]).abs() as f64).sum::<f64>() / pixels.len() as f64
}

#[test]
fn error_falls_with_the_texture_size() {
    // A bigger texture is measurably better (its cost is in `penumbra bench`).
    let gpu = GpuContext::new().unwrap();
    let scene = scenes::by_name("planar-receivers").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let reference = common::render_on(&renderer, "reference", &[]);
    let mae_by_size: Vec<(&str, Vec<f64>)> = ["128", "512", "1024", "2048"]
        .into_iter()
        .map(|size| {
            let images = common::render_on(&renderer, "projective_texture", &[("size", size), ("filter", "bilinear"), ("blur", "0")]);
            let per_light: Vec<f64> = (0..scene.lights.len()).map(|l| mae(&images, &reference, l)).collect();
            eprintln!("size {size} bilinear blur 0: MAE {per_light:.4?}");
            (size, per_light)
        })
        .collect();
    for pair in mae_by_size.windows(2) {
        let ((small, coarse), (big, fine)) = (&pair[0], &pair[1]);
        for l in 0..scene.lights.len() {
            assert!(fine[l] < 0.8 * coarse[l], "light {l}: MAE {} at size {big} is not below {} at size {small}", fine[l], coarse[l]);
        }
    }
}

/// A tall and a low box under a sun, as two meshes or merged into one.
fn two_boxes(one_mesh: bool) -> Scene {
    let mut b = SceneBuilder::new("two boxes");
    b.mesh("ground", shapes::plane(Vec3::ZERO, Vec3::Y, 5.0), Vec3::splat(0.8));
    let tall = shapes::cuboid(Vec3::new(-1.0, 1.0, 0.0), Vec3::new(0.3, 1.0, 0.6), Quat::IDENTITY);
    let low = shapes::cuboid(Vec3::new(0.6, 0.4, 0.0), Vec3::new(0.5, 0.4, 0.6), Quat::IDENTITY);
    if one_mesh {
        let mut merged = tall;
        let base = merged.ws_positions.len() as u32;
        merged.ws_positions.extend(low.ws_positions);
        merged.ws_normals.extend(low.ws_normals);
        merged.triangles.extend(low.triangles.iter().map(|t| t.map(|i| i + base)));
        b.mesh("boxes", merged, Vec3::splat(0.6));
    } else {
        b.mesh("tall", tall, Vec3::splat(0.6)).mesh("low", low, Vec3::splat(0.6));
    }
    let sun = LightKind::Directional { ws_direction: Vec3::new(1.0, -0.8, 0.0).normalize(), irradiance: Vec3::splat(2.0) };
    b.light("sun", sun).camera(Vec3::new(2.0, 4.0, 5.0), Vec3::new(0.0, 0.5, 0.0))
}

#[test]
fn every_object_shadows_the_others_but_not_itself() {
    let gpu = GpuContext::new().unwrap();
    // The top of the low box (y = 0.8, 0.1 < x < 1.1), which the tall box shadows.
    let low_top = |images: &FrameImages| -> (usize, usize) {
        let on_top: Vec<usize> = (0..images.ws_position.len())
            .filter(|&i| images.ws_position[i].is_some_and(|p| (p.y - 0.8).abs() < 1e-4 && p.x > 0.1))
            .collect();
        (on_top.len(), on_top.iter().filter(|&&i| images.visibility[0][i] < 0.5).count())
    };
    let (pixels, reference_shadowed) = low_top(&render(&gpu, &two_boxes(false), FRAME, "reference", &[]));
    let (_, separate) = low_top(&render(&gpu, &two_boxes(false), FRAME, "projective_texture", &[]));
    let (_, merged) = low_top(&render(&gpu, &two_boxes(true), FRAME, "projective_texture", &[]));
    eprintln!("low box top: {pixels} pixels, shadowed: reference {reference_shadowed}, separate meshes {separate}, one mesh {merged}");
    assert!(reference_shadowed > pixels / 5, "the tall box must shadow part of the low one");
    assert!(separate.abs_diff(reference_shadowed) < reference_shadowed / 10, "another object's shadow must be cast");
    // What remains on one mesh is the ground's silhouette texels along the top's edges.
    assert!(merged <= pixels / 50, "a mesh must not shadow itself: {merged} shadowed pixels");
}

#[test]
fn receivers_behind_the_light_get_no_back_projected_shadow() {
    // A point light between the ground (with a box on it) and a ceiling: the ceiling is behind
    // the light's frustum, where the projection mirrors the box's shadow through the light.
    let scene = SceneBuilder::new("ceiling behind the light")
        .ground()
        .mesh("ceiling", shapes::plane(Vec3::new(0.0, 2.0, 0.0), -Vec3::Y, 2.0), Vec3::splat(0.8))
        .mesh("box", shapes::cuboid(Vec3::new(0.7, 0.3, 0.0), Vec3::splat(0.3), Quat::IDENTITY), Vec3::splat(0.6))
        .light("point", LightKind::Point { ws_position: Vec3::new(0.0, 1.2, 0.0), intensity: Vec3::splat(10.0) })
        .camera(Vec3::new(0.0, 0.9, 4.5), Vec3::new(0.0, 1.1, 0.0));
    let gpu = GpuContext::new().unwrap();
    let images = render(&gpu, &scene, FRAME, "projective_texture", &[]);
    let ceiling: Vec<usize> =
        (0..images.ws_position.len()).filter(|&i| images.ws_position[i].is_some_and(|p| (p.y - 2.0).abs() < 1e-4)).collect();
    let ground_shadow = (0..images.ws_position.len())
        .filter(|&i| images.ws_position[i].is_some_and(|p| p.y.abs() < 1e-4) && images.visibility[0][i] < 0.5)
        .count();
    let false_shadows = ceiling.iter().filter(|&&i| images.visibility[0][i] < 1.0).count();
    eprintln!("{} ceiling pixels, {false_shadows} shadowed; {ground_shadow} shadowed ground pixels", ceiling.len());
    assert!(ceiling.len() > 3_000 && ground_shadow > 300, "the view must hold the ceiling and the box's shadow");
    assert_eq!(false_shadows, 0, "nothing lies between the light and the ceiling");
}

/// Pixels that `projective_texture` shadows (S < 0.5) although the reference gives them the
/// whole light (S ≥ 0.999) and so does the reference at every pixel within `RIM` of them:
/// false shadows away from any shadow edge. A shadow edge in the wrong place by a texel shows at
/// the rim of a real shadow; the stripes, streaks and blobs of a receiver reading the ground
/// behind it as its occluder lie in the open.
fn open_false_shadows(technique: &[f32], reference: &[f32], width: usize) -> usize {
    const RIM: i64 = 2;
    let height = (reference.len() / width) as i64;
    let lit = |x: i64, y: i64| !(0..width as i64).contains(&x) || !(0..height).contains(&y) || reference[y as usize * width + x as usize] >= 0.999;
    (0..reference.len())
        .filter(|&i| {
            let (x, y) = ((i % width) as i64, (i / width) as i64);
            technique[i] < 0.5 && (-RIM..=RIM).all(|dy| (-RIM..=RIM).all(|dx| lit(x + dx, y + dy)))
        })
        .count()
}

#[test]
fn no_stripes_or_blobs_where_the_reference_is_lit() {
    // The built-in scenes at their default parameters, as the README's report shows them. Without
    // the in-front test (`occludes` in projective_texture.wgsl; ids.wgsl stores each texel's
    // depth) a box's side or a sphere near its terminator, which the light grazes, reads the ground
    // behind it as its occluder: on lavapipe 193 open false shadows on area-light, 51 on cornell,
    // 36 on spot-room, 4 on mesh-on-plane and 6 on plane-sphere. What is left are lines where a floor seen at a grazing angle from the
    // light meets an edge of a box (cornell 18, spot-room 9 on lavapipe): each texel is wider
    // than the gap; with `size=4096` they are 1 and 3.
    const BOUNDS: &[(&str, usize)] = &[("area-light", 0), ("plane-sphere", 0), ("mesh-on-plane", 0), ("cornell", 24), ("spot-room", 12)];
    let gpu = GpuContext::new().unwrap();
    let frame = Frame::square(192, 7);
    let mut failures = Vec::new();
    for &(name, bound) in BOUNDS {
        let scene = scenes::by_name(name).unwrap();
        let renderer = common::renderer(&gpu, &scene, frame);
        let reference = common::render_on(&renderer, "reference", &[]);
        let images = common::render_on(&renderer, "projective_texture", &[]);
        for light in 0..scene.lights.len() {
            let open = open_false_shadows(&images.visibility[light], &reference.visibility[light], frame.width as usize);
            eprintln!("{name}, light {light}: {open} open false shadows (bound {bound})");
            if open > bound {
                failures.push(format!("{name}, light {light}: {open} > {bound}"));
            }
        }
    }
    assert!(failures.is_empty(), "false shadows in the open: {failures:?}");
}
