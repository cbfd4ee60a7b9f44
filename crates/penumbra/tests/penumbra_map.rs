//! `penumbra_map`'s properties: the outer penumbra of a straight edge is the light's irradiance
//! past it (against the reference), punctual and directional lights keep the hard map's
//! shadow bit for bit, `light_size` gives them a penumbra, and the silhouette budget is a clear
//! error. Its S_l RMSE beside the other soft techniques is in tests/reference_bounds.txt.

mod common;

use common::{Frame, render_on};
use glam::{Quat, Vec3};
use penumbra_scene::{LightKind, Scene, builtin, shapes};

const FRAME: Frame = Frame::square(160, 7);

/// area-light with its box and sphere replaced by one thin plate whose straight edge runs
/// along z at x = 0, 1 m below the 1 m rect light (3 m up): the outer penumbra on the ground
/// spans x ∈ [0, 1], where a straight edge is the whole occluder the light sees.
fn plate_under_rect() -> Scene {
    let mut scene = builtin::by_name("area-light").unwrap();
    let ground = scene.meshes.iter().position(|m| m.name.contains("ground")).expect("area-light has a ground");
    let LightKind::Area(area) = &scene.lights[0].kind else { panic!("area-light has an area light") };
    let emitter = area.mesh;
    let material = scene.meshes[ground].material;
    let plate = shapes::cuboid(Vec3::new(-3.0, 2.0, 0.0), Vec3::new(3.0, 0.02, 4.0), Quat::IDENTITY).into_mesh("plate", material);
    scene.meshes = vec![scene.meshes[ground].clone(), plate, scene.meshes[emitter].clone()];
    let LightKind::Area(area) = &mut scene.lights[0].kind else { unreachable!() };
    area.mesh = 2;
    scene.name = "plate-under-rect".into();
    penumbra_scene::validate::validate(scene).unwrap()
}

/// Outside the hard shadow, within the straight edge's penumbra, S_l is the reference's: the
/// light's outline clipped by the plane through the receiver and the edge, its irradiance by
/// Lambert's formula (toward the light's centre, where the truth weighs by the ground's normal).
#[test]
fn a_straight_edge_s_outer_penumbra_is_the_light_it_lets_through() {
    let gpu = penumbra_gpu::GpuContext::new().unwrap();
    let scene = plate_under_rect();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let reference = render_on(&renderer, "reference", &[("light_samples", "1024")]);
    let hard = render_on(&renderer, "shadow_map", &[]);
    let penumbra = render_on(&renderer, "penumbra_map", &[]);
    let paper = render_on(&renderer, "penumbra_map", &[("intensity", "paper")]);
    let (s, s_ref, s_hard, s_paper) = (&penumbra.visibility[0], &reference.visibility[0], &hard.visibility[0], &paper.visibility[0]);
    // The outer penumbra on the ground: lit by the centre, partly shadowed in the truth.
    let outer: Vec<usize> = (0..s.len())
        .filter(|&i| reference.ws_position[i].is_some_and(|p| p.y < 0.01 && p.x > 0.02) && s_hard[i] == 1.0 && s_ref[i] < 0.97)
        .collect();
    assert!(outer.len() > 300, "the outer penumbra covers {} pixels", outer.len());
    let mean = |f: &dyn Fn(usize) -> f32| outer.iter().map(|&i| f(i) as f64).sum::<f64>() / outer.len() as f64;
    let worst = outer.iter().map(|&i| (s[i] - s_ref[i]).abs()).fold(0.0f32, f32::max);
    let error = mean(&|i| (s[i] - s_ref[i]).abs());
    let hard_error = mean(&|i| (s_hard[i] - s_ref[i]).abs());
    let paper_error = mean(&|i| (s_paper[i] - s_ref[i]).abs());
    eprintln!("outer penumbra ({} pixels): mean |ΔS| {error:.4} (hard {hard_error:.4}, paper {paper_error:.4}), worst {worst:.4}", outer.len());
    // Measured on lavapipe: mean 0.0029, worst 0.0115 (the reference's 1024 samples' noise).
    assert!(error < 0.008 && worst < 0.03, "mean |ΔS| {error}, worst {worst}");
    // The hard map and the paper's intensity both miss it (the paper's ramp starts at 0).
    assert!(hard_error > 5.0 * error && paper_error > 5.0 * error, "hard {hard_error}, paper {paper_error}, coverage {error}");
}

/// A point light, a spot and a sun have no size: penumbra_map is then the hard map, bit for
/// bit; with `light_size` they get a penumbra (S_l strictly between 0 and 1 on the ground).
#[test]
fn lights_without_a_size_keep_the_hard_map_and_light_size_gives_them_one() {
    let gpu = penumbra_gpu::GpuContext::new().unwrap();
    for name in ["plane-sphere", "spot-room", "plane-sphere-sun"] {
        let scene = common::scenes::by_name(name).unwrap();
        let renderer = common::renderer(&gpu, &scene, FRAME);
        let hard = render_on(&renderer, "shadow_map", &[]);
        let penumbra = render_on(&renderer, "penumbra_map", &[]);
        assert!(hard.visibility == penumbra.visibility, "{name}: penumbra_map without a light size differs from the hard map");
        let size = if name == "plane-sphere-sun" { "0.1" } else { "1.5" };
        let soft = render_on(&renderer, "penumbra_map", &[("light_size", size)]);
        let between = soft.visibility[0].iter().zip(&hard.visibility[0]).filter(|&(&s, &h)| h == 1.0 && s > 0.02 && s < 0.98).count();
        assert!(between > 50, "{name}: light_size={size} softens {between} pixels");
    }
}

#[test]
fn a_silhouette_over_max_edges_is_an_error_naming_the_light() {
    let gpu = penumbra_gpu::GpuContext::new().unwrap();
    let scene = builtin::by_name("area-light").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let error = penumbra::build_technique("penumbra_map", &common::sets(&[("max_edges", "8")]), &renderer).err().expect("area-light's sphere has more than 8 silhouette edges");
    let message = error.to_string();
    assert!(message.contains("max_edges=8") && message.contains("rect light") && message.contains("silhouette edges"), "{message}");
}
