//! `area_subdivision` beyond the bounds table (issue 14): its shadow edge is the true edge at
//! any zoom, T-junctions in a receiver do not crack it, and its debug AOV draws the polygons.

mod common;

use common::{Frame, foreground, misclassified, render_on, renderer};
use glam::Vec3;
use penumbra_gpu::GpuContext;
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{Camera, LightKind, Projection, Scene};
use penumbra_trace::ReferenceScene;

/// Where the sphere's shadow on the ground ends, on the line from under the sphere away from
/// the light (bisection on the reference tracer's own shadow rays, to 1 µm).
fn shadow_edge(scene: &Scene) -> Vec3 {
    let reference = ReferenceScene::new(scene).unwrap();
    let LightKind::Point { ws_position: light, .. } = scene.lights[0].kind else { panic!("a point light") };
    let away = Vec3::new(-light.x, 0.0, -light.z).normalize();
    let lit = |s: f32| {
        let q = away * s + Vec3::Y * 1e-3;
        !reference.bvh.occluded(q, light - q, 0.999)
    };
    let (mut shadowed, mut open) = (0.0f32, 6.0f32);
    assert!(!lit(shadowed) && lit(open), "no shadow edge on the line");
    while open - shadowed > 1e-6 {
        let mid = 0.5 * (shadowed + open);
        if lit(mid) { open = mid } else { shadowed = mid }
    }
    away * open
}

/// `scene` seen from its own camera's eye, zoomed `zoom` times onto `target`.
fn zoomed(mut scene: Scene, target: Vec3, zoom: f32) -> Scene {
    let eye = scene.cameras[0].world_from_camera.w_axis.truncate();
    let Projection::Perspective { yfov, .. } = scene.cameras[0].projection else { panic!("a perspective camera") };
    let projection = Projection::Perspective { yfov: yfov / zoom, aspect: None, znear: 0.1, zfar: Some(100.0) };
    scene.cameras[0] = Camera::look_at("zoomed", eye, target, Vec3::Y, projection);
    scene
}

/// The bound for an exact technique: at most 0.05 % of pixels misclassified.
const EXACT: f64 = 0.0005;

/// Pixels within `radius` of the reference's shadow boundary (a neighbour on the other side
/// of S = 0.5), where a technique's resolution shows.
fn near_boundary(s_ref: &[f32], mask: &[bool], size: usize, radius: i64) -> Vec<bool> {
    let shadowed = |i: usize| s_ref[i] < 0.5;
    (0..s_ref.len())
        .map(|i| {
            let (x, y) = ((i % size) as i64, (i / size) as i64);
            mask[i]
                && (-radius..=radius).any(|dy| {
                    (-radius..=radius).any(|dx| {
                        let (u, v) = (x + dx, y + dy);
                        (0..size as i64).contains(&u) && (0..size as i64).contains(&v) && {
                            let j = (v * size as i64 + u) as usize;
                            mask[j] && shadowed(j) != shadowed(i)
                        }
                    })
                })
        })
        .collect()
}

#[test]
fn the_shadow_edge_stays_exact_zoomed_in_where_a_shadow_map_does_not() {
    let gpu = GpuContext::new().unwrap();
    let plane_sphere = common::scenes::by_name("plane-sphere").unwrap();
    let edge = shadow_edge(&plane_sphere);
    for zoom in [1.0, 16.0] {
        let scene = zoomed(plane_sphere.clone(), edge, zoom);
        let r = renderer(&gpu, &scene, Frame::square(128, 3).raw());
        let reference = render_on(&r, "reference", &[]);
        let mask = foreground(&reference);
        let shadowed = (0..mask.len()).filter(|&i| mask[i] && reference.visibility[0][i] < 0.5).count();
        let pixels = mask.iter().filter(|m| **m).count();
        let edge_in_view = if zoom > 1.0 { shadowed > pixels / 10 && shadowed < 9 * pixels / 10 } else { shadowed > 200 };
        assert!(edge_in_view, "zoom {zoom}: the edge is not in view ({shadowed} of {pixels} pixels shadowed)");
        let exact = render_on(&r, "area_subdivision", &[]).visibility.swap_remove(0);
        let map = render_on(&r, "shadow_map", &[]).visibility.swap_remove(0);
        let edge = near_boundary(&reference.visibility[0], &mask, 128, 2);
        let (exact_all, map_all) = (misclassified(&exact, &reference.visibility[0], &mask), misclassified(&map, &reference.visibility[0], &mask));
        let (exact_edge, map_edge) = (misclassified(&exact, &reference.visibility[0], &edge), misclassified(&map, &reference.visibility[0], &edge));
        eprintln!(
            "zoom {zoom}: misclassified: area_subdivision {:.4} % (within 2 px of the edge {:.2} %), shadow_map {:.4} % ({:.2} %)",
            100.0 * exact_all,
            100.0 * exact_edge,
            100.0 * map_all,
            100.0 * map_edge
        );
        assert!(exact_all <= EXACT, "zoom {zoom}: area_subdivision {:.4} % (bound 0.05 %)", 100.0 * exact_all);
        if zoom > 1.0 {
            // The contrast: near the edge the exact polygons stay right, the map's texels do not.
            assert!(exact_edge <= 0.01, "zoom {zoom}: area_subdivision {:.2} % wrong near the edge", 100.0 * exact_edge);
            assert!(map_all > EXACT && map_edge > 10.0 * exact_edge.max(0.001), "zoom {zoom}: shadow_map {:.4} % ({:.2} % near the edge): its texels should show at 16×", 100.0 * map_all, 100.0 * map_edge);
        }
    }
}

/// A ground of three triangles with a T-junction (the middle of one's long edge is a corner
/// of the other two) under a box whose shadow falls across that point, lit by a point light.
fn t_junction_scene() -> Scene {
    let p = |x: f32, z: f32| Vec3::new(x, 0.0, z);
    let ws_positions = vec![p(-4.0, -4.0), p(4.0, -4.0), p(4.0, 4.0), p(-4.0, 4.0), p(0.0, 0.0)];
    // Counter-clockwise seen from above (+Y): (a, b, c) with (b − a) × (c − a) along +Y.
    let triangles = vec![[0, 2, 1], [0, 3, 4], [4, 3, 2]];
    let ground = Geometry { ws_normals: vec![Vec3::Y; 5], ws_positions, triangles };
    let mut builder = common::scenes::SceneBuilder::new("t-junction");
    builder.mesh("ground", ground, Vec3::splat(0.8));
    builder.mesh("box", shapes::cuboid(Vec3::new(-0.6, 0.6, 0.6), Vec3::splat(0.4), glam::Quat::from_rotation_y(0.3)), Vec3::splat(0.6));
    builder.light("point", LightKind::Point { ws_position: Vec3::new(-2.0, 4.0, 2.0), intensity: Vec3::splat(50.0) });
    builder.camera(Vec3::new(0.0, 5.0, 4.0), Vec3::ZERO)
}

#[test]
fn a_t_junction_in_the_receiver_does_not_crack_the_shadow() {
    let gpu = GpuContext::new().unwrap();
    let scene = t_junction_scene();
    let r = renderer(&gpu, &scene, Frame::square(192, 3).raw());
    let reference = render_on(&r, "reference", &[]);
    let mask = foreground(&reference);
    let shadowed = (0..mask.len()).filter(|&i| mask[i] && reference.visibility[0][i] < 0.5).count();
    assert!(shadowed > 300, "only {shadowed} shadowed pixels");
    let images = render_on(&r, "area_subdivision", &[]);
    let off = misclassified(&images.visibility[0], &reference.visibility[0], &mask);
    eprintln!("t-junction: {:.4} % misclassified ({shadowed} shadowed pixels)", 100.0 * off);
    assert!(off <= EXACT, "{:.4} % misclassified (bound 0.05 %)", 100.0 * off);
}

#[test]
fn the_debug_aov_draws_the_shadow_polygons_and_their_outlines() {
    let gpu = GpuContext::new().unwrap();
    let scene = common::scenes::by_name("plane-sphere").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(128, 3).raw());
    let mut technique = penumbra::build_technique("area_subdivision", &[], &r).unwrap();
    let frame = r.render(&mut technique).unwrap();
    let aovs = r.debug_aovs(&mut technique, &["shadow_polygons"]).unwrap();
    let images = r.read_images(frame).unwrap();
    let channel = |name: &str| &aovs[0].channels.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no channel {name}")).1;
    let (outline, marked) = (channel("light0.outline"), channel("light0.shadowed"));
    // The polygons are where S_l is 0 and the light faces the surface; the outlines lie on them.
    let s = &images.visibility[0];
    let agree = (0..s.len()).filter(|&i| images.ws_position[i].is_some() && (marked[i] > 0.5) == (s[i] < 0.5)).count();
    let surface = images.ws_position.iter().filter(|p| p.is_some()).count();
    let outlined = outline.iter().filter(|&&o| o > 0.5).count();
    eprintln!("shadow_polygons: {outlined} outline pixels; the polygons agree with S_l on {agree} of {surface} surface pixels");
    assert!(outlined > 100, "{outlined} outline pixels");
    assert!(agree as f64 >= 0.99 * surface as f64, "the marked polygons differ from S_l on {} pixels", surface - agree);
}
