//! `radiosity` (issue 16) against closed forms and against `reference --set bounces=8`, the
//! truth with the same light transport (Lambertian interreflection, next-event estimation at
//! every bounce).

mod common;

use common::{Frame, render_on, renderer};
use glam::{Quat, Vec3};
use penumbra_gpu::GpuContext;
use penumbra_scene::{AreaLight, AreaShape, Camera, Light, LightKind, Material, Projection, Scene, shapes};

fn luminance(l: Vec3) -> f64 {
    l.dot(Vec3::new(0.2126, 0.7152, 0.0722)) as f64
}

/// A 2 m box seen from inside, its walls wound to face inward, every wall emitting 1 and
/// reflecting `albedo` (tests/indirect.rs's box).
fn glowing_box(albedo: f32) -> Scene {
    let mut mesh = shapes::cuboid(Vec3::ZERO, Vec3::ONE, Quat::IDENTITY).into_mesh("box", 0);
    mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    mesh.ws_normals.iter_mut().for_each(|n| *n = -*n);
    let mut scene = Scene { name: "glowing box".into(), ..Default::default() };
    scene.materials.push(Material { name: "wall".into(), base_color: Vec3::splat(albedo), emission: Vec3::ONE, double_sided: false, ..Default::default() });
    scene.meshes.push(mesh);
    scene.lights.push(Light { name: "walls".into(), kind: LightKind::Area(AreaLight { shape: AreaShape::Mesh, radiance: Vec3::ONE, two_sided: false, mesh: 0 }) });
    let projection = Projection::Perspective { yfov: 1.2, aspect: None, znear: 0.01, zfar: Some(10.0) };
    scene.cameras.push(Camera::look_at("inside", Vec3::new(0.1, 0.2, 0.3), Vec3::new(-1.0, -0.5, -0.2), Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// In a closed box of uniform emission L_e and reflectance ρ every point's radiance is the
/// geometric series L_e (1 + ρ + ρ² + …) = L_e / (1 − ρ). The box is a mesh light, so its
/// patches are emitters and every transfer goes through the form factors: ray-cast ones are
/// exact polygon integrals (measured within 1e-5 of the series), the hemicube's are sums of
/// texel delta form factors from each patch's centre with the elements' values averaged at the
/// vertices (measured +0.77 % for ρ = 0.3, +1.32 % for 0.5 at N = 128: the hemicube sees a
/// patch's neighbours from its centre only).
#[test]
fn a_glowing_box_converges_to_the_geometric_series() {
    let gpu = GpuContext::new().unwrap();
    for (albedo, raycast_bound, hemicube_bound) in [(0.3f32, 0.001, 0.010), (0.5, 0.001, 0.017)] {
        let scene = glowing_box(albedo);
        let r = renderer(&gpu, &scene, Frame::square(32, 3));
        for (form_factors, bound) in [("raycast", raycast_bound), ("hemicube", hemicube_bound)] {
            let images = render_on(&r, "radiosity", &[("form_factors", form_factors), ("element_area", "0.1"), ("tolerance", "1e-4")]);
            let mean = images.radiance.iter().map(|l| l.x as f64).sum::<f64>() / images.radiance.len() as f64;
            let expected = 1.0 / (1.0 - albedo as f64);
            eprintln!("ρ = {albedo}, {form_factors}: mean radiance {mean:.4}, closed form {expected:.4}");
            assert!((mean / expected - 1.0).abs() < bound, "ρ = {albedo}, {form_factors}: {mean:.4} against {expected:.4}");
        }
    }
}

/// Radiance error measured over 4 × 4-pixel blocks away from shadow boundaries: the blocks'
/// mean |L − L_ref| / L_ref (blocks average the reference's path noise down), and the signed
/// error of the whole image's mean.
struct RadianceError {
    block_relative: f64,
    mean_relative: f64,
    flip: f64,
}

fn radiance_error(images: &penumbra::FrameImages, reference: &penumbra::FrameImages, width: u32, height: u32) -> RadianceError {
    let foreground = common::foreground(reference);
    let background: Vec<bool> = foreground.iter().map(|f| !f).collect();
    let mut near_boundary = vec![false; foreground.len()];
    for s in &reference.visibility {
        let mask = penumbra_metrics::boundary_mask(s, &background, width, height, 2).unwrap();
        near_boundary.iter_mut().zip(mask).for_each(|(n, m)| *n |= m);
    }
    let (w, block) = (width as usize, 4usize);
    let mut errors = Vec::new();
    for by in (0..height as usize).step_by(block) {
        for bx in (0..w).step_by(block) {
            let pixels: Vec<usize> = (by..by + block).flat_map(|y| (bx..bx + block).map(move |x| y * w + x)).collect();
            if pixels.iter().any(|&i| !foreground[i] || near_boundary[i]) {
                continue;
            }
            let sum = |image: &[Vec3]| pixels.iter().map(|&i| luminance(image[i])).sum::<f64>();
            let (l, l_ref) = (sum(&images.radiance), sum(&reference.radiance));
            if l_ref > 0.0 {
                errors.push((l - l_ref).abs() / l_ref);
            }
        }
    }
    let mean = |image: &[Vec3]| (0..image.len()).filter(|&i| foreground[i]).map(|i| luminance(image[i])).sum::<f64>();
    let srgb = |image: &[Vec3]| penumbra_metrics::tonemap_srgb8(image, 1.0);
    let flip = penumbra_metrics::flip_ldr(&srgb(&reference.radiance), &srgb(&images.radiance), width, height, 67.0).unwrap();
    RadianceError {
        block_relative: errors.iter().sum::<f64>() / errors.len().max(1) as f64,
        mean_relative: mean(&images.radiance) / mean(&reference.radiance) - 1.0,
        flip: flip.iter().map(|&f| f as f64).sum::<f64>() / flip.len() as f64,
    }
}

/// Cornell's radiance against `reference bounces=8`: what eight bounces leave out is below
/// 0.725⁹ ≈ 5.5 % of the light in a box of albedo at most 0.725 (a bound; the walls' mean is
/// lower, and most light leaves through the open front), and radiosity stops at 0.1 % unshot.
/// The bounds are about 1.25 × what lavapipe measures, at three element sizes, and the error
/// must fall as the elements shrink (the automatic size is about 0.0005 m² here). The blocks'
/// reference noise (256 paths a pixel, 16 pixels a block) is about 1 %.
#[test]
fn cornell_matches_the_reference_with_interreflection() {
    let gpu = GpuContext::new().unwrap();
    let scene = penumbra_scene::builtin::by_name("cornell").unwrap();
    let (width, height) = (64, 64);
    let r = renderer(&gpu, &scene, Frame::square(width, 3));
    let reference = render_on(&r, "reference", &[("bounces", "8"), ("bounce_samples", "256"), ("light_samples", "64")]);
    let foreground = common::foreground(&reference);
    // form_factors, element_area, then bounds on the block error, |mean error|, FLIP and S_l
    // misclassified. The ray-cast rows must improve row by row.
    let rows = [
        // Measured: 0.0705, −0.0213, 0.1150, 0 %.
        ("raycast", "0.0064", 0.088, 0.027, 0.144, 0.005),
        // Measured: 0.0304, −0.0115, 0.0670, 0 %.
        ("raycast", "0.0016", 0.038, 0.015, 0.084, 0.005),
        // Measured: 0.0121, −0.0051, 0.0426, 0 %.
        ("raycast", "0.0004", 0.016, 0.007, 0.054, 0.005),
        // Measured: 0.0492, −0.0048, 0.0758, 0 %: the hemicube's element values averaged at
        // the vertices blur more than ray-cast vertex values at the same size.
        ("hemicube", "0.0016", 0.062, 0.007, 0.095, 0.005),
    ];
    let mut last = f64::INFINITY;
    for (form_factors, element_area, block_bound, mean_bound, flip_bound, misclassified_bound) in rows {
        let images = render_on(&r, "radiosity", &[("form_factors", form_factors), ("element_area", element_area)]);
        let error = radiance_error(&images, &reference, width, height);
        let misclassified = common::misclassified(&images.visibility[0], &reference.visibility[0], &foreground);
        eprintln!(
            "{form_factors}, element_area {element_area}: block relative error {:.4}, mean {:+.4}, FLIP {:.4}, S_l misclassified {:.4} %",
            error.block_relative,
            error.mean_relative,
            error.flip,
            misclassified * 100.0
        );
        assert!(error.block_relative < block_bound, "element_area {element_area}: block error {:.4} ≥ {block_bound}", error.block_relative);
        assert!(error.mean_relative.abs() < mean_bound, "element_area {element_area}: mean error {:+.4}", error.mean_relative);
        assert!(error.flip < flip_bound, "element_area {element_area}: FLIP {:.4} ≥ {flip_bound}", error.flip);
        assert!(misclassified < misclassified_bound, "element_area {element_area}: S_l misclassified {misclassified}");
        if form_factors == "raycast" {
            assert!(error.block_relative < last, "the error grew as the elements shrank");
            last = error.block_relative;
        }
    }
}

fn build_error(scene: &Scene, pairs: &[(&str, &str)]) -> String {
    let gpu = GpuContext::new().unwrap();
    let r = renderer(&gpu, scene, Frame::square(16, 0));
    match penumbra::build_technique("radiosity", &common::sets(pairs), &r) {
        Ok(_) => panic!("{pairs:?} built"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_parameters_say_what_is_wrong() {
    let scene = penumbra_scene::builtin::by_name("cornell").unwrap();
    // The uniform meshing needs more elements than allowed: the count it needs is in the error.
    let error = build_error(&scene, &[("max_elements", "100")]);
    assert!(error.contains("needs") && error.contains("max_elements=100") && error.contains("raise max_elements to"), "{error}");
    let desc = penumbra::registry::find("radiosity").unwrap();
    for (pairs, expected) in [(vec![("hemicube", "33"), ("form_factors", "hemicube")], "odd"), (vec![("form_factors", "radiant")], "form_factors"), (vec![("tolerance", "0")], "tolerance")] {
        let error = desc.parse(&common::sets(&pairs)).unwrap_err().to_string();
        assert!(error.contains(expected), "{pairs:?}: {error}");
    }
}

/// With no light at all, nothing lights the scene: the solution is black (a warning says so),
/// never an error or a NaN; what shows is the emission alone (cornell's lamp panel), as in the
/// unshadowed frame.
#[test]
fn a_scene_without_light_is_black() {
    let gpu = GpuContext::new().unwrap();
    let mut scene = penumbra_scene::builtin::by_name("cornell").unwrap();
    scene.lights.clear();
    let r = renderer(&gpu, &scene, Frame::square(16, 0));
    let (images, none) = (render_on(&r, "radiosity", &[]), render_on(&r, "none", &[]));
    assert!(images.radiance.iter().zip(&none.radiance).all(|(l, e)| l == e), "light from nowhere");
    assert!(images.radiance.iter().filter(|l| **l == Vec3::ZERO).count() > images.radiance.len() / 2);
}

/// Radiosity needs no closed mesh: three pages of an open book share one edge (no two-manifold
/// there) under a point light, and each page still lights the others.
#[test]
fn non_manifold_meshes_work() {
    let gpu = GpuContext::new().unwrap();
    let mut mesh = penumbra_scene::Mesh {
        name: "book".into(),
        ws_positions: Vec::new(),
        ws_normals: Vec::new(),
        uvs: None,
        lightmap_uvs: None,
        triangles: Vec::new(),
        material: 0,
    };
    for angle in [0.3f32, 1.2, 2.1] {
        let out = Vec3::new(angle.cos(), angle.sin(), 0.0);
        let base = mesh.ws_positions.len() as u32;
        mesh.ws_positions.extend([Vec3::ZERO, Vec3::Z, Vec3::Z + out, out]);
        // Both sides face the light somewhere: the pages are double-sided paper.
        let normal = out.cross(Vec3::Z).normalize();
        mesh.ws_normals.extend([normal; 4]);
        mesh.triangles.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    }
    let mut scene = Scene { name: "book".into(), ..Default::default() };
    scene.materials.push(Material { name: "paper".into(), base_color: Vec3::splat(0.8), emission: Vec3::ZERO, double_sided: true, ..Default::default() });
    scene.meshes.push(mesh);
    scene.lights.push(Light { name: "lamp".into(), kind: LightKind::Point { ws_position: Vec3::new(0.2, 3.0, 0.5), intensity: Vec3::splat(10.0) } });
    let projection = Projection::Perspective { yfov: 1.0, aspect: None, znear: 0.01, zfar: Some(100.0) };
    scene.cameras.push(Camera::look_at("front", Vec3::new(0.3, 1.0, 3.0), Vec3::new(0.0, 0.5, 0.5), Vec3::Y, projection));
    let scene = penumbra_scene::validate::validate(scene).unwrap();
    let r = renderer(&gpu, &scene, Frame::square(32, 0));
    let direct = render_on(&r, "radiosity", &[("max_shots", "0"), ("ambient", "false")]);
    let solved = render_on(&r, "radiosity", &[]);
    let total = |images: &penumbra::FrameImages| images.radiance.iter().map(|l| luminance(*l)).sum::<f64>();
    assert!(solved.radiance.iter().all(|l| l.is_finite()));
    assert!(total(&direct) > 0.0 && total(&solved) > 1.01 * total(&direct), "the pages light each other: {} → {}", total(&direct), total(&solved));
}
