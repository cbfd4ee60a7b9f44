//! `planar_projection`'s properties beyond its agreement with the reference tracer on the
//! planar receivers (rows of tests/reference_bounds.txt: directional, point and spot lights, a
//! light below an object's top, receivers in batches): no anti-shadows, S_l = the unshadowed
//! term on everything that is not a planar receiver, no shadow from below a receiver, named
//! receivers, and more receivers than stencil ids.

mod common;

use penumbra::frame::Terminator;
use common::scenes::{self, SceneBuilder};
use common::{Frame, render};
use glam::{Quat, Vec3};
use penumbra::FrameImages;
use penumbra::planar_projection::receivers::{self, Selection};
use penumbra_gpu::GpuContext;
use penumbra_scene::{LightKind, Scene, shapes};

/// Pixels of `mask` and how the technique's S_l and the reference's disagree on them.
struct Agreement {
    pixels: usize,
    shadowed: usize,
    false_lit: usize,
    false_shadowed: usize,
}

impl Agreement {
    fn measure(technique: &[f32], reference: &[f32], mask: &[bool]) -> Agreement {
        let mut a = Agreement { pixels: 0, shadowed: 0, false_lit: 0, false_shadowed: 0 };
        for ((&s, &r), _) in technique.iter().zip(reference).zip(mask).filter(|(_, m)| **m) {
            a.pixels += 1;
            a.shadowed += (r < 0.5) as usize;
            a.false_lit += (s - r > 0.5) as usize;
            a.false_shadowed += (r - s > 0.5) as usize;
        }
        a
    }
}

#[test]
fn everything_but_the_planar_receivers_keeps_the_unshadowed_term() {
    // The documented limitation: no shadows on curved surfaces (balls, bunny), which the
    // reference does shadow there.
    let gpu = GpuContext::new().unwrap();
    let scene = scenes::by_name("planar-receivers").unwrap();
    let frame = Frame { width: 128, height: 96, seed: 7, terminator: Terminator::Offset };
    let planar = render(&gpu, &scene, frame, "planar_projection", &[]);
    let none = render(&gpu, &scene, frame, "none", &[]);
    let reference = render(&gpu, &scene, frame, "reference", &[]);
    let mask = common::planar_receivers(&scene, &planar);
    let off_receivers: Vec<bool> = mask.iter().map(|m| !m).collect();
    let mut missed_shadows = 0;
    for l in 0..scene.lights.len() {
        let differing = (0..mask.len()).filter(|&i| off_receivers[i] && planar.visibility[l][i] != none.visibility[l][i]).count();
        assert_eq!(differing, 0, "light {l}: off the receivers, S_l must be the unshadowed term");
        let missed = Agreement::measure(&planar.visibility[l], &reference.visibility[l], &off_receivers);
        eprintln!("light {l}: {} false-lit pixels off the planar receivers", missed.false_lit);
        missed_shadows += missed.false_lit;
    }
    // The spot lights the balls and the bunny so that, with the terminator offset, they cast
    // nothing onto themselves at this size; the sun and the point light still show the limit.
    assert!(missed_shadows > 0, "the curved surfaces' missing shadows must show");
}

/// Planar projection and the reference on one small scene, and the planar-receiver mask.
fn planar_and_reference(scene: &Scene) -> (FrameImages, FrameImages, Vec<bool>) {
    let gpu = GpuContext::new().unwrap();
    let planar = render(&gpu, scene, Frame::square(128, 7), "planar_projection", &[]);
    let reference = render(&gpu, scene, Frame::square(128, 7), "reference", &[]);
    let mask = common::planar_receivers(scene, &planar);
    (planar, reference, mask)
}

#[test]
fn an_object_below_the_ground_casts_no_shadow_on_it() {
    let scene = SceneBuilder::new("buried box")
        .ground()
        .mesh("buried", shapes::cuboid(Vec3::new(0.0, -1.5, 0.0), Vec3::new(1.0, 1.0, 1.0), Quat::IDENTITY), Vec3::splat(0.5))
        .light("sun", LightKind::Directional { ws_direction: Vec3::new(0.3, -1.0, 0.2).normalize(), irradiance: Vec3::splat(3.0) })
        .light("point", LightKind::Point { ws_position: Vec3::new(1.0, 3.0, 0.5), intensity: Vec3::splat(50.0) })
        .camera(Vec3::new(0.0, 6.0, 5.0), Vec3::ZERO);
    let (planar, reference, mask) = planar_and_reference(&scene);
    for l in 0..scene.lights.len() {
        let ground = Agreement::measure(&planar.visibility[l], &reference.visibility[l], &mask);
        assert!(ground.pixels > 5_000);
        assert_eq!(ground.shadowed, 0, "light {l}: the reference sees no shadow on the ground");
        assert_eq!(ground.false_shadowed, 0, "light {l}: the buried box must cast nothing onto the ground");
    }
}

#[test]
fn a_light_below_the_top_of_an_object_casts_no_anti_shadow() {
    let scene = scenes::by_name("light-below-the-top").unwrap();
    let (planar, reference, mask) = planar_and_reference(&scene);
    let ground = Agreement::measure(&planar.visibility[0], &reference.visibility[0], &mask);
    assert!(ground.shadowed > 300, "the pillar's real shadow must be in view");
    // The anti-shadow would land on the ground beyond the light (x > 1 m); the true shadow
    // lies on the pillar's far side (x < -1.3 m).
    let beyond_the_light =
        (0..mask.len()).filter(|&i| mask[i] && planar.ws_position[i].is_some_and(|p| p.x > 0.5) && planar.visibility[0][i] < 0.5).count();
    let in_view = planar.ws_position.iter().filter(|p| p.is_some_and(|p| p.x > 1.0 && p.y.abs() < 1e-4)).count();
    assert!(in_view > 2_000, "the camera must see where the anti-shadow would be");
    assert_eq!(beyond_the_light, 0, "no anti-shadow beyond the light");
}

#[test]
fn named_receivers_limit_the_shadows_to_those_meshes() {
    let gpu = GpuContext::new().unwrap();
    let scene = scenes::by_name("planar-receivers").unwrap();
    let frame = Frame { width: 96, height: 72, seed: 7, terminator: Terminator::Offset };
    let all = render(&gpu, &scene, frame, "planar_projection", &[]);
    let ground_only = render(&gpu, &scene, frame, "planar_projection", &[("receivers", "ground")]);
    let none = render(&gpu, &scene, frame, "none", &[]);
    for l in 0..scene.lights.len() {
        for i in 0..all.visibility[l].len() {
            let on_ground = all.ws_position[i].is_some_and(|p| p.y.abs() < 1e-4 && all.ws_normal[i].y > 0.999);
            let expected = if on_ground { all.visibility[l][i] } else { none.visibility[l][i] };
            assert_eq!(ground_only.visibility[l][i], expected, "light {l}, pixel {i}");
        }
    }
    let renderer = common::renderer(&gpu, &scene, Frame::square(32, 0));
    let sets = [("receivers".to_string(), "ground,roof".to_string())];
    let e = penumbra::build_technique("planar_projection", &sets, &renderer).err().expect("an unknown mesh is an error");
    assert!(e.to_string().contains("no mesh 'roof'"), "{e}");
}

#[test]
fn the_box_field_has_more_receivers_than_stencil_ids() {
    // 49 boxes of different heights: 295 planar receivers, two batches of 8-bit stencil ids,
    // whose shadows the box-field row of tests/reference_bounds.txt checks.
    let scene = scenes::by_name("box-field").unwrap();
    assert_eq!(receivers::find_receivers(&scene, &Selection::Auto, &common::RECEIVER_SETTINGS).unwrap().len(), 1 + 49 * 6);
}
