//! Ray offsets: no self-shadowing acne on lit surfaces, no light leaking through a 1 mm wall,
//! and penumbra's visibility conventions for punctual lights.

mod common;

use common::{add_area_light, lighting, no_progress, scene};
use glam::{Quat, Vec3};
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{AreaShape, LightKind};
use penumbra_trace::rng::Pcg32;
use penumbra_trace::{ReferenceScene, ReferenceSettings, TraceError, gbuffer_lighting};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// `count` points on the triangles of `g`, interpolated in f32 from random barycentrics as a
/// rasterizer does, with `g`'s face normal.
fn surface_points(g: &Geometry, count: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut rng = Pcg32::new(seed, 9);
    (0..count)
        .map(|i| {
            let t = g.triangles[i % g.triangles.len()];
            let [a, b, c] = t.map(|k| g.ws_positions[k as usize]);
            let (mut u, mut v) = (rng.next_f32(), rng.next_f32());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            (a * (1.0 - u - v) + b * u + c * v, shapes::face_normal(a, b, c).normalize())
        })
        .collect()
}

/// `count` points within about 1 m of the centre of quad `g` (its diagonal's midpoint), on its
/// first triangle: small coordinates on a triangle with far-away vertices.
fn points_near_center(g: &Geometry, count: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut rng = Pcg32::new(seed, 5);
    let [a, b, c] = g.triangles[0].map(|k| g.ws_positions[k as usize]);
    (0..count)
        .map(|_| {
            let (u, v) = (0.006 * rng.next_f32(), 0.5 + 0.006 * (rng.next_f32() - 0.5));
            (a * (1.0 - u - v) + b * u + c * v, shapes::face_normal(a, b, c).normalize())
        })
        .collect()
}

#[test]
fn lit_planes_have_no_acne_at_any_scale_or_light_angle() {
    // One plane through the world origin with vertices 100 m out (small points, large
    // triangles), one 600 m away; both tilted off the axes.
    let planes = [
        shapes::quad(Vec3::new(0.5, 0.2, -0.3), Vec3::new(90.0, 12.0, 3.0), Vec3::new(-2.0, 9.0, 85.0)),
        shapes::quad(Vec3::new(480.0, 60.0, -350.0), Vec3::new(20.0, 3.0, 1.0), Vec3::new(-1.0, 4.0, 18.0)),
    ];
    for plane in planes {
        let n = shapes::face_normal(plane.ws_positions[0], plane.ws_positions[1], plane.ws_positions[2]).normalize();
        let center = plane.ws_positions.iter().sum::<Vec3>() / 4.0;
        let along = (plane.ws_positions[1] - plane.ws_positions[0]).normalize();
        let lights = vec![
            LightKind::Point { ws_position: center + n * 5.0, intensity: Vec3::ONE },
            // Grazing: 0.6° above the plane, 300 m away.
            LightKind::Point { ws_position: center + along * 300.0 + n * 3.0, intensity: Vec3::ONE },
            LightKind::Directional { ws_direction: -(along + n * 0.01).normalize(), irradiance: Vec3::ONE },
            LightKind::Directional { ws_direction: -(n + along * 0.5).normalize(), irradiance: Vec3::ONE },
        ];
        // The area light in a scene of its own, so that its emitter shadows no other light.
        let mut area = scene(vec![plane.clone()], vec![]);
        let rect = AreaShape::Rect { center: center + n * 2.0, u_half: along * 0.5, v_half: n.cross(along) * 0.5 };
        add_area_light(&mut area, rect, Vec3::ONE, true);
        let mut points = surface_points(&plane, 3000, 1);
        points.extend(points_near_center(&plane, 2000, 4));
        for s in [scene(vec![plane.clone()], lights), area] {
            let reference = ReferenceScene::new(&s).expect("a small scene");
            let out = lighting(&reference, &points, 4, 0);
            for (l, visibility) in out.visibility.iter().enumerate() {
                let acne = visibility.iter().filter(|&&v| v != 1.0).count();
                assert_eq!(
                    acne,
                    0,
                    "light {l} of the plane at {center}: {acne} of {} points self-shadowed",
                    points.len()
                );
            }
        }
    }
}

#[test]
fn light_does_not_leak_through_a_one_millimetre_wall() {
    // A 2 × 2 m wall 1 mm thick, far from the origin and near it; lights on its +z side;
    // receivers on its −z face with normals pointing through the wall at the lights (the worst
    // case: a shading normal on the wrong side), and on the floor right behind it.
    for wall_center in [Vec3::new(40.0, 1.0, -25.0), Vec3::new(0.3, 1.0, 0.2)] {
        let wall = shapes::cuboid(wall_center, Vec3::new(1.0, 1.0, 0.0005), Quat::IDENTITY);
        let back = Geometry {
            ws_positions: wall.ws_positions.clone(),
            ws_normals: wall.ws_normals.clone(),
            triangles: wall.triangles.iter().copied().filter(|t| wall.ws_normals[t[0] as usize].z < -0.5).collect(),
        };
        let lights = vec![
            LightKind::Point { ws_position: wall_center + Vec3::new(0.3, 0.2, 1.5), intensity: Vec3::ONE },
            LightKind::Directional { ws_direction: Vec3::new(0.1, -0.2, -1.0).normalize(), irradiance: Vec3::ONE },
        ];
        let mut s = scene(vec![wall.clone()], lights);
        let rect = AreaShape::Rect {
            center: wall_center + Vec3::new(0.0, 0.0, 1.0),
            u_half: Vec3::X * 0.4,
            v_half: -Vec3::Y * 0.4,
        };
        add_area_light(&mut s, rect, Vec3::ONE, false);
        let reference = ReferenceScene::new(&s).expect("a small scene");
        let mut points: Vec<(Vec3, Vec3)> =
            surface_points(&back, 2000, 2).into_iter().map(|(p, _)| (p, Vec3::Z)).collect();
        points
            .extend(surface_points(&back, 500, 3).into_iter().map(|(p, _)| (p, Vec3::new(0.3, 0.5, 1.0).normalize())));
        let out = lighting(&reference, &points, 16, 0);
        for (l, visibility) in out.visibility.iter().enumerate() {
            let leaks = visibility.iter().filter(|&&v| v != 0.0).count();
            assert_eq!(
                leaks,
                0,
                "light {l}, wall at {wall_center}: {leaks} of {} points see through 1 mm",
                points.len()
            );
        }
    }
}

#[test]
fn punctual_conventions_faces_away_spot_cone_and_directional_at_infinity() {
    let blocker = shapes::quad(Vec3::new(0.0, 500.0, 0.0), Vec3::X * 10.0, Vec3::Z * 10.0);
    let lights = vec![
        LightKind::Point { ws_position: Vec3::new(0.0, 3.0, 0.0), intensity: Vec3::ONE },
        // Aimed away from the receivers: outside the cone, but S is visibility only.
        LightKind::Spot {
            ws_position: Vec3::new(0.0, 3.0, 0.0),
            ws_direction: Vec3::Y,
            intensity: Vec3::ONE,
            inner_cone: 0.1,
            outer_cone: 0.2,
        },
        // Straight down: blocked by the quad 500 m up.
        LightKind::Directional { ws_direction: -Vec3::Y, irradiance: Vec3::ONE },
    ];
    let s = scene(vec![blocker], lights);
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let out = lighting(
        &reference,
        &[(Vec3::ZERO, Vec3::Y), (Vec3::ZERO, -Vec3::Y), (Vec3::new(20.0, 0.0, 0.0), Vec3::Y)],
        1,
        0,
    );
    assert_eq!(out.visibility[0], [1.0, 0.0, 1.0], "point light: S = 0 where N·L ≤ 0");
    assert_eq!(out.visibility[1], [1.0, 0.0, 1.0], "spot: the cone does not enter S");
    assert_eq!(out.irradiance[1][0], Vec3::ZERO, "spot: outside the cone there is no irradiance");
    assert_eq!(out.visibility[2], [0.0, 0.0, 1.0], "directional: blocked 500 m up, lit beside the blocker");
    assert!(out.irradiance[0][0].x > 0.0 && out.irradiance[2][2].x == 1.0);
}

#[test]
fn background_is_lit_progress_reaches_the_end_and_cancellation_stops() {
    let s = scene(
        vec![shapes::plane(Vec3::ZERO, Vec3::Y, 1.0)],
        vec![LightKind::Point { ws_position: Vec3::Y, intensity: Vec3::ONE }],
    );
    let reference = ReferenceScene::new(&s).expect("a small scene");
    let mut points = vec![Some(penumbra_trace::ShadingPoint::at(Vec3::new(0.1, 0.0, 0.1), -Vec3::Y)); 1000];
    points[3] = None;
    let settings = ReferenceSettings { light_samples: 1, seed: 0 };
    let done = AtomicUsize::new(0);
    let progress = |p: penumbra_trace::Progress| {
        assert_eq!(p.total, 1000);
        done.fetch_max(p.done, Ordering::Relaxed);
    };
    let out =
        gbuffer_lighting(&reference, &points, &settings, &progress, &AtomicBool::new(false)).expect("not cancelled");
    assert_eq!((out.visibility[0][3], out.visibility[0][4]), (1.0, 0.0), "background is 1, a surface facing away 0");
    assert_eq!(done.load(Ordering::Relaxed), 1000);
    let cancelled = gbuffer_lighting(&reference, &points, &settings, &no_progress, &AtomicBool::new(true));
    assert_eq!(cancelled, Err(TraceError::Cancelled));
}
