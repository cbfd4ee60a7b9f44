//! `projective_texture` against the reference tracer on the planar-receiver scene of
//! tests/planar_projection.rs: a stated error bound per variant, error falling with the
//! texture size, and no back-projection onto receivers behind the light.

use glam::{Quat, Vec3};
use penumbra::{FrameImages, FrameSettings, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::{Camera, Light, LightKind, Material, Projection, Scene, builtin, shapes};

const WIDTH: u32 = 256;
const HEIGHT: u32 = 192;

fn render(gpu: &GpuContext, scene: &Scene, technique: &str, sets: &[(&str, &str)]) -> FrameImages {
    let settings = FrameSettings { width: WIDTH, height: HEIGHT, camera: 0, spp: 1, seed: 7 };
    let renderer = Renderer::new(gpu, scene, &settings).unwrap();
    let sets: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let mut technique = penumbra::build_technique(technique, &sets, &renderer).unwrap();
    let frame = renderer.render(&mut technique).unwrap();
    renderer.read_images(frame).unwrap()
}

fn material(scene: &mut Scene, name: &str, albedo: Vec3) -> usize {
    scene.materials.push(Material { name: name.to_string(), base_color: albedo, emission: Vec3::ZERO, double_sided: false });
    scene.materials.len() - 1
}

fn add(scene: &mut Scene, name: &str, geometry: shapes::Geometry, albedo: Vec3) {
    let m = material(scene, name, albedo);
    scene.meshes.push(geometry.into_mesh(name, m));
}

fn finish(mut scene: Scene, ws_eye: Vec3, ws_target: Vec3, lights: Vec<(&str, LightKind)>) -> Scene {
    scene.lights = lights.into_iter().map(|(name, kind)| Light { name: name.to_string(), kind }).collect();
    let projection = Projection::Perspective { yfov: 55f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(100.0) };
    scene.cameras.push(Camera::look_at("main", ws_eye, ws_target, Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// The scene of tests/planar_projection.rs: ground, two walls, two boxes, two balls (one above
/// a box) and the bunny; a directional, a point and a spot light.
fn planar_scene() -> Scene {
    let mut s = Scene { name: "planar receivers".to_string(), ..Default::default() };
    add(&mut s, "ground", shapes::plane(Vec3::ZERO, Vec3::Y, 6.0), Vec3::splat(0.8));
    add(&mut s, "back wall", shapes::quad(Vec3::new(0.0, 2.0, -4.0), Vec3::X * 6.0, Vec3::Y * 2.0), Vec3::splat(0.7));
    add(&mut s, "left wall", shapes::quad(Vec3::new(-5.0, 2.0, 1.0), Vec3::Z * -5.0, Vec3::Y * 2.0), Vec3::splat(0.7));
    add(&mut s, "box", shapes::cuboid(Vec3::new(1.2, 0.6, -0.8), Vec3::splat(0.6), Quat::from_rotation_y(0.4)), Vec3::new(0.3, 0.45, 0.8));
    add(
        &mut s,
        "slab",
        shapes::cuboid(Vec3::new(-2.2, 0.75, 0.8), Vec3::new(0.4, 0.75, 0.9), Quat::from_rotation_y(-0.3)),
        Vec3::new(0.6, 0.6, 0.5),
    );
    add(&mut s, "ball", shapes::uv_sphere(Vec3::new(0.8, 0.7, 1.8), 0.7, 48, 24), Vec3::new(0.8, 0.35, 0.25));
    add(&mut s, "ball over the box", shapes::uv_sphere(Vec3::new(1.2, 1.75, -0.8), 0.35, 32, 16), Vec3::new(0.8, 0.6, 0.2));
    let bunny = builtin::by_name("mesh-on-plane").unwrap().meshes.into_iter().find(|m| m.name == "bunny").unwrap();
    let offset = Vec3::new(-1.5, 0.0, -2.2);
    let geometry = shapes::Geometry {
        ws_positions: bunny.ws_positions.iter().map(|&p| p + offset).collect(),
        ws_normals: bunny.ws_normals,
        triangles: bunny.triangles,
    };
    add(&mut s, "bunny", geometry, Vec3::new(0.8, 0.75, 0.7));
    let spot_position = Vec3::new(-1.0, 4.5, 4.0);
    let lights = vec![
        ("sun", LightKind::Directional { ws_direction: Vec3::new(-1.0, -0.75, -0.25).normalize(), irradiance: Vec3::splat(1.5) }),
        ("point", LightKind::Point { ws_position: Vec3::new(3.5, 3.5, 1.0), intensity: Vec3::splat(30.0) }),
        (
            "spot",
            LightKind::Spot {
                ws_position: spot_position,
                ws_direction: (Vec3::new(-1.5, 0.0, -2.0) - spot_position).normalize(),
                intensity: Vec3::splat(60.0),
                inner_cone: 25f32.to_radians(),
                outer_cone: 40f32.to_radians(),
            },
        ),
    ];
    finish(s, Vec3::new(5.5, 5.0, 6.5), Vec3::new(-1.0, 0.5, -1.0), lights)
}

/// S_l errors over the foreground pixels of one light.
#[derive(Debug)]
struct Errors {
    misclassified: f64,
    mae: f64,
}

fn errors(technique: &FrameImages, reference: &FrameImages, light: usize) -> Errors {
    let (mut n, mut wrong, mut abs) = (0usize, 0usize, 0.0f64);
    for i in 0..technique.ws_position.len() {
        if technique.ws_position[i].is_none() {
            continue;
        }
        let d = (technique.visibility[light][i] - reference.visibility[light][i]).abs();
        n += 1;
        wrong += (d > 0.5) as usize;
        abs += d as f64;
    }
    Errors { misclassified: wrong as f64 / n as f64, mae: abs / n as f64 }
}

/// Misclassified fraction bounds per (size, filter, blur) and light (sun, point, spot) on the
/// planar scene at 256 × 192, about 1.25 × what lavapipe measures. The error is texel-sized:
/// shadow edges, and silhouette texels of a nearer object shadowing the pixels beside them
/// (box faces next to their edges, the ground along the wall bases); plus the bunny's missing
/// self-shadows, which no size removes.
const BOUNDS: &[(&str, &str, &str, [f64; 3])] = &[
    ("128", "bilinear", "0", [0.0115, 0.0165, 0.0240]),
    ("512", "nearest", "0", [0.0040, 0.0048, 0.0085]),
    ("512", "bilinear", "0", [0.0035, 0.0044, 0.0072]),
    ("1024", "bilinear", "0", [0.0019, 0.0021, 0.0038]),
    ("1024", "bilinear", "2", [0.0017, 0.0021, 0.0035]),
    ("2048", "bilinear", "0", [0.0014, 0.0013, 0.0023]),
];

#[test]
fn projective_texture_is_within_its_bounds_and_its_size_trades_error() {
    let gpu = GpuContext::new().unwrap();
    let scene = planar_scene();
    let reference = render(&gpu, &scene, "reference", &[]);
    let mut mae_by_size = Vec::new();
    for &(size, filter, blur, bounds) in BOUNDS {
        let images = render(&gpu, &scene, "projective_texture", &[("size", size), ("filter", filter), ("blur", blur)]);
        let per_light: Vec<Errors> = (0..scene.lights.len()).map(|l| errors(&images, &reference, l)).collect();
        for (l, (e, bound)) in per_light.iter().zip(bounds).enumerate() {
            eprintln!(
                "size {size} {filter} blur {blur}, light {l}: misclassified {:.3} % (bound {:.2} %), MAE {:.4}",
                100.0 * e.misclassified,
                100.0 * bound,
                e.mae
            );
            assert!(
                e.misclassified <= bound,
                "size {size} {filter} blur {blur}, light {l}: {:.3} % misclassified",
                100.0 * e.misclassified
            );
        }
        if filter == "bilinear" && blur == "0" {
            mae_by_size.push((size, per_light));
        }
    }
    // A bigger texture is measurably better (its cost is in `penumbra bench`).
    for pair in mae_by_size.windows(2) {
        let ((small, coarse), (big, fine)) = (&pair[0], &pair[1]);
        for l in 0..scene.lights.len() {
            assert!(
                fine[l].mae < 0.8 * coarse[l].mae,
                "light {l}: MAE {} at size {big} is not below {} at size {small}",
                fine[l].mae,
                coarse[l].mae
            );
        }
    }
}

fn two_boxes(one_mesh: bool) -> Scene {
    let mut s = Scene { name: "two boxes".to_string(), ..Default::default() };
    add(&mut s, "ground", shapes::plane(Vec3::ZERO, Vec3::Y, 5.0), Vec3::splat(0.8));
    let tall = shapes::cuboid(Vec3::new(-1.0, 1.0, 0.0), Vec3::new(0.3, 1.0, 0.6), Quat::IDENTITY);
    let low = shapes::cuboid(Vec3::new(0.6, 0.4, 0.0), Vec3::new(0.5, 0.4, 0.6), Quat::IDENTITY);
    if one_mesh {
        let mut merged = tall;
        let base = merged.ws_positions.len() as u32;
        merged.ws_positions.extend(low.ws_positions);
        merged.ws_normals.extend(low.ws_normals);
        merged.triangles.extend(low.triangles.iter().map(|t| t.map(|i| i + base)));
        add(&mut s, "boxes", merged, Vec3::splat(0.6));
    } else {
        add(&mut s, "tall", tall, Vec3::splat(0.6));
        add(&mut s, "low", low, Vec3::splat(0.6));
    }
    let sun = LightKind::Directional { ws_direction: Vec3::new(1.0, -0.8, 0.0).normalize(), irradiance: Vec3::splat(2.0) };
    finish(s, Vec3::new(2.0, 4.0, 5.0), Vec3::new(0.0, 0.5, 0.0), vec![("sun", sun)])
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
    let (pixels, reference_shadowed) = low_top(&render(&gpu, &two_boxes(false), "reference", &[]));
    let (_, separate) = low_top(&render(&gpu, &two_boxes(false), "projective_texture", &[]));
    let (_, merged) = low_top(&render(&gpu, &two_boxes(true), "projective_texture", &[]));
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
    let mut s = Scene { name: "ceiling behind the light".to_string(), ..Default::default() };
    add(&mut s, "ground", shapes::plane(Vec3::ZERO, Vec3::Y, 6.0), Vec3::splat(0.8));
    add(&mut s, "ceiling", shapes::plane(Vec3::new(0.0, 2.0, 0.0), -Vec3::Y, 2.0), Vec3::splat(0.8));
    add(&mut s, "box", shapes::cuboid(Vec3::new(0.7, 0.3, 0.0), Vec3::splat(0.3), Quat::IDENTITY), Vec3::splat(0.6));
    let point = LightKind::Point { ws_position: Vec3::new(0.0, 1.2, 0.0), intensity: Vec3::splat(10.0) };
    let scene = finish(s, Vec3::new(0.0, 0.9, 4.5), Vec3::new(0.0, 1.1, 0.0), vec![("point", point)]);
    let gpu = GpuContext::new().unwrap();
    let images = render(&gpu, &scene, "projective_texture", &[]);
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
