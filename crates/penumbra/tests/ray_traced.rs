//! `ray_traced` against the reference (issue 13). Hard shadows are rows of
//! reference_bounds.txt (at most 0.01 % of pixels differ); here: area lights traced to the
//! reference's own samples, the error falling with the samples, the bilateral filter, and the
//! traversal's robustness (shared edges and vertices, a tree deeper than a short stack).

mod common;

use common::{Frame, differing, foreground, render_on, renderer, rmse};
use glam::Vec3;
use penumbra::ray_traced::RayBatch;
use penumbra_gpu::GpuContext;
use penumbra_scene::{AreaShape, LightKind, Scene};
use penumbra_trace::{Bvh, PrimRef, Ray};

/// `area-light` with its rectangle light turned into an emissive-mesh light (the same two
/// triangles, sampled by area through their CDF).
fn area_mesh_light() -> Scene {
    let mut scene = common::scenes::by_name("area-light").unwrap();
    scene.name = "area-mesh-light".into();
    for light in &mut scene.lights {
        if let LightKind::Area(area) = &mut light.kind {
            area.shape = AreaShape::Mesh;
        }
    }
    scene
}

fn scene(name: &str) -> Scene {
    if name == "area-mesh-light" { area_mesh_light() } else { common::scenes::by_name(name).unwrap() }
}

/// The bound: at most 0.05 % of pixels off by more than 1/N from `reference
/// light_samples=N` with the same seed. Every light shape: rect, two-sided rect, disk, sphere,
/// mesh.
const SAME_SAMPLES_OFF: f64 = 0.0005;

#[test]
fn area_lights_trace_the_references_own_samples() {
    let gpu = GpuContext::new().unwrap();
    for scene_name in ["area-light", "cornell", "area-light-two-sided", "plane-sphere-disk", "plane-sphere-ball", "area-mesh-light"] {
        let scene = scene(scene_name);
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        for n in [4u32, 16] {
            let reference = render_on(&r, "reference", &[("light_samples", &n.to_string())]);
            let mask = foreground(&reference);
            let soft = reference.visibility[0].iter().zip(&mask).filter(|&(&v, &m)| m && v > 0.05 && v < 0.95).count();
            assert!(soft > 150, "{scene_name}: only {soft} penumbra pixels: the comparison would prove little");
            let images = render_on(&r, "ray_traced", &[("samples", &n.to_string())]);
            for l in 0..scene.lights.len() {
                let off = differing(&images.visibility[l], &reference.visibility[l], &mask, 1.0 / n as f32);
                let e = rmse(&images.visibility[l], &reference.visibility[l], &mask);
                eprintln!("{scene_name} N = {n} light {l}: {:.4} % of pixels off by more than 1/N, RMSE {e:.6}", 100.0 * off);
                assert!(off <= SAME_SAMPLES_OFF, "{scene_name} N = {n} light {l}: {:.4} % off by more than 1/N (bound 0.05 %)", 100.0 * off);
            }
        }
    }
}

/// S_l RMSE against the 1 024-sample reference at N = 1, 4, 16, 64 (128², seed 3), with and
/// without the bilateral filter: bounds about 1.25 × what lavapipe measures. Without the
/// filter the error must fall with N; with it, it must be at least 10 % lower than without at
/// N ≤ 4, what the filter is for (at N ≥ 16 its blur of 128² penumbrae a few pixels wide costs
/// about as much as the noise it removes: cornell 0.0146 against 0.0130 at N = 16).
const CONVERGENCE: &[(&str, [f64; 4], [f64; 4])] = &[
    // scene, RMSE bounds at N = 1, 4, 16, 64 without the filter, then with it
    // lavapipe: 0.19946, 0.07651, 0.03939, 0.03228; bilateral 0.13881, 0.06458, 0.03919, 0.03292
    ("area-light", [0.2493, 0.0956, 0.0492, 0.0404], [0.1735, 0.0807, 0.0490, 0.0412]),
    // lavapipe: 0.20591, 0.03614, 0.01302, 0.00472; bilateral 0.11819, 0.02167, 0.01460, 0.00859
    ("cornell", [0.2574, 0.0452, 0.0163, 0.0059], [0.1477, 0.0271, 0.0183, 0.0107]),
    // lavapipe: 0.11283, 0.05917, 0.04083, 0.02676; bilateral 0.07852, 0.05216, 0.04112, 0.02739
    ("plane-sphere-disk", [0.1410, 0.0740, 0.0510, 0.0335], [0.0982, 0.0652, 0.0514, 0.0342]),
];

#[test]
fn the_error_falls_with_the_samples_and_the_filter_lowers_it() {
    let gpu = GpuContext::new().unwrap();
    for &(scene_name, bounds, filtered_bounds) in CONVERGENCE {
        let scene = scene(scene_name);
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let reference = render_on(&r, "reference", &[("light_samples", "1024")]);
        let mask = foreground(&reference);
        let error = |n: &str, denoise: &str| rmse(&render_on(&r, "ray_traced", &[("samples", n), ("denoise", denoise)]).visibility[0], &reference.visibility[0], &mask);
        let ns = ["1", "4", "16", "64"];
        let plain: Vec<f64> = ns.iter().map(|n| error(n, "none")).collect();
        let filtered: Vec<f64> = ns.iter().map(|n| error(n, "bilateral")).collect();
        eprintln!("{scene_name}: S_l RMSE at N = 1, 4, 16, 64: {plain:.5?}; bilateral {filtered:.5?}");
        for i in 0..4 {
            assert!(plain[i] <= bounds[i], "{scene_name}: RMSE {:.5} at N = {} over {}", plain[i], ns[i], bounds[i]);
            assert!(filtered[i] <= filtered_bounds[i], "{scene_name}: bilateral RMSE {:.5} at N = {} over {}", filtered[i], ns[i], filtered_bounds[i]);
        }
        assert!(plain.windows(2).all(|w| w[1] < w[0]), "{scene_name}: the error does not fall with N: {plain:?}");
        assert!((0..2).all(|i| filtered[i] < 0.9 * plain[i]), "{scene_name}: the filter does not lower the error by 10 % at N ≤ 4: {filtered:?} against {plain:?}");
    }
}

/// The triangles of a closed mesh (flat, welded), as the BVH takes them.
fn closed_mesh_triangles(positions: &[Vec3], triangles: &[[u32; 3]]) -> (Vec<[Vec3; 3]>, Vec<PrimRef>) {
    let tris: Vec<[Vec3; 3]> = triangles.iter().map(|t| t.map(|i| positions[i as usize])).collect();
    let refs = (0..tris.len() as u32).map(|triangle| PrimRef { mesh: 0, triangle }).collect();
    (tris, refs)
}

#[test]
fn rays_through_shared_edges_and_vertices_do_not_leak() {
    let gpu = GpuContext::new().unwrap();
    // An octahedron (vertices on the axes) and a cube (two triangles a face): every vertex and
    // every point below has dyadic coordinates, so the targets lie exactly on edges and vertices.
    let octahedron = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    let octahedron_faces: Vec<[u32; 3]> = (0..8u32)
        .map(|f| {
            let (x, y, z) = (f & 1, 2 + ((f >> 1) & 1), 4 + ((f >> 2) & 1));
            [x, y, z]
        })
        .collect();
    let mut cube = Vec::new();
    for i in 0..8u32 {
        cube.push(Vec3::new(if i & 1 == 0 { -1.0 } else { 1.0 }, if i & 2 == 0 { -1.0 } else { 1.0 }, if i & 4 == 0 { -1.0 } else { 1.0 }));
    }
    let cube_faces: Vec<[u32; 3]> = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
        .iter()
        .flat_map(|q: &[u32; 4]| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    for (name, positions, faces) in [("octahedron", &octahedron[..], &octahedron_faces), ("cube", &cube[..], &cube_faces)] {
        let (tris, refs) = closed_mesh_triangles(positions, faces);
        // Targets: every vertex, and points along every edge (the cube's face diagonals too).
        let mut targets: Vec<Vec3> = positions.to_vec();
        for t in &tris {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                targets.extend((1..16).map(|k| a + (b - a) * (k as f32 / 16.0)));
            }
        }
        let origins = [Vec3::ZERO, Vec3::new(0.25, -0.125, 0.0625), Vec3::new(-0.375, 0.25, 0.125), Vec3::new(0.0, 0.0, 0.5)];
        let rays: Vec<Ray> = origins
            .iter()
            .flat_map(|&o| targets.iter().map(move |&t| Ray { ws_origin: o, ws_direction: t - o, t_max: 4.0 }))
            .collect();
        let bvh = Bvh::from_triangles(tris, refs).unwrap();
        let gpu_answers = RayBatch::new(&gpu, &bvh.flatten()).unwrap().occluded(&rays).unwrap();
        let leaks: Vec<&Ray> = rays.iter().zip(&gpu_answers).filter(|(_, o)| !**o).map(|(r, _)| r).collect();
        eprintln!("{name}: {} rays through edges and vertices, {} leak on the GPU", rays.len(), leaks.len());
        assert!(leaks.is_empty(), "{name}: {} of {} rays leak, e.g. {:?}", leaks.len(), rays.len(), &leaks[..leaks.len().min(4)]);
        assert!(rays.iter().all(|r| bvh.occluded(r.ws_origin, r.ws_direction, r.t_max)), "{name}: the CPU leaks");
    }
}

/// Triangles spaced and sized in a geometric series along x, all in the plane y = z: the SAH
/// peels them off one level at a time, so the BVH is deep.
fn deep_chain(count: usize) -> (Vec<[Vec3; 3]>, Vec<PrimRef>) {
    let tris: Vec<[Vec3; 3]> = (0..count)
        .map(|i| {
            let s = 1.1f32.powi(i as i32 - 100);
            [Vec3::new(s, 0.0, 0.0), Vec3::new(1.3 * s, 0.0, 0.0), Vec3::new(s, 0.3 * s, 0.3 * s)]
        })
        .collect();
    let refs = (0..count as u32).map(|triangle| PrimRef { mesh: 0, triangle }).collect();
    (tris, refs)
}

#[test]
fn a_deep_tree_is_traced_right_and_a_short_stack_fails_clearly() {
    let gpu = GpuContext::new().unwrap();
    let (tris, refs) = deep_chain(600);
    let bvh = Bvh::from_triangles(tris, refs).unwrap();
    let flat = bvh.flatten();
    let mut rng = penumbra_trace::rng::Pcg32::new(5, 9);
    let mut rays = Vec::new();
    for _ in 0..4000 {
        let x = 1.6f32.powf(40.0 * rng.next_f32() - 22.0);
        let o = Vec3::new(x, 0.1 * x * rng.next_f32(), 1.0);
        let d = Vec3::new(x * (rng.next_f32() - 0.5), x * (rng.next_f32() - 0.5) * 0.2, -2.0);
        rays.push(Ray { ws_origin: o, ws_direction: d, t_max: 1.0 });
    }
    // Rays along x beside the triangles' plane cross most boxes and hit nothing: the deepest walks.
    for k in 0..64 {
        let y = 0.01 + 1e-4 * k as f32;
        rays.push(Ray { ws_origin: Vec3::new(1e-9, y, 2.0 * y), ws_direction: Vec3::X, t_max: 1e30 });
    }
    let cpu: Vec<bool> = rays.iter().map(|r| bvh.occluded(r.ws_origin, r.ws_direction, r.t_max)).collect();
    assert!(cpu.iter().filter(|&&o| o).count() > 200, "too few occluded rays to prove anything");
    let gpu_answers = RayBatch::new(&gpu, &flat).unwrap().occluded(&rays).unwrap();
    let wrong = cpu.iter().zip(&gpu_answers).filter(|(a, b)| a != b).count();
    eprintln!("deep chain: {} levels, stack of {}; {wrong} of {} rays differ from the CPU", bvh.stats().max_depth, flat.stack_entries, rays.len());
    assert!(flat.stack_entries > 24, "the chain is not deep: a stack of {} suffices", flat.stack_entries);
    assert_eq!(wrong, 0);
    let short = RayBatch::with_stack(&gpu, &flat, 8).unwrap().occluded(&rays);
    let error = short.expect_err("a stack of 8 on this tree must report its overflow, not answer").to_string();
    assert!(error.contains("stack"), "{error}");
}

#[test]
fn bad_sample_counts_are_refused() {
    let desc = penumbra::registry::find("ray_traced").unwrap();
    for bad in ["0", "4097", "-3", "many"] {
        let error = desc.parse(&common::sets(&[("samples", bad)])).unwrap_err().to_string();
        assert!(error.contains("samples"), "samples={bad}: {error}");
    }
    assert!(desc.parse(&common::sets(&[("denoise", "gaussian")])).is_err());
}

#[test]
fn hard_shadows_are_the_references_with_the_raw_terminator_too() {
    // Under `--terminator raw` shadows start at the flat triangles themselves (h = 0), where
    // the bunny's smooth normals make the most grazing rays of any scene.
    let gpu = GpuContext::new().unwrap();
    for name in ["mesh-on-plane", "mesh-on-plane-sun"] {
        let scene = common::scenes::by_name(name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(192, 3).raw());
        let reference = render_on(&r, "reference", &[]);
        let images = render_on(&r, "ray_traced", &[]);
        let mask = foreground(&reference);
        let off = common::misclassified(&images.visibility[0], &reference.visibility[0], &mask);
        eprintln!("{name} (raw terminator): {:.4} % of pixels differ", 100.0 * off);
        assert!(off <= 0.0001, "{name}: {:.4} % of pixels differ from the reference (bound 0.01 %)", 100.0 * off);
    }
}

/// Through cut-outs and translucent casters (`foliage`: leaf cards, a picket fence, two panes)
/// the GPU's transmittance is the reference's on the same samples: the sun's S_l to 10⁻⁵ on
/// all but 0.01 % of pixels, the area light's within 1/N as for opaque scenes.
#[test]
fn cut_outs_and_translucent_casters_trace_the_references_own_samples() {
    let gpu = GpuContext::new().unwrap();
    let scene = scene("foliage");
    let r = renderer(&gpu, &scene, Frame::square(128, 3));
    let n = 16u32;
    let reference = render_on(&r, "reference", &[("light_samples", &n.to_string())]);
    let images = render_on(&r, "ray_traced", &[("samples", &n.to_string())]);
    let mask = foreground(&reference);
    for (l, light) in scene.lights.iter().enumerate() {
        let partial = reference.visibility[l].iter().zip(&mask).filter(|&(&v, &m)| m && v > 0.05 && v < 0.95).count();
        assert!(partial > 100, "light {l}: only {partial} partly lit pixels: the comparison would prove little");
        let (tolerance, bound) = if light.is_punctual() { (1e-5, 0.0001) } else { (1.0 / n as f32, SAME_SAMPLES_OFF) };
        let off = differing(&images.visibility[l], &reference.visibility[l], &mask, tolerance);
        eprintln!("foliage light {l}: {:.4} % of pixels off by more than {tolerance}", 100.0 * off);
        assert!(off <= bound, "foliage light {l}: {:.4} % of pixels off by more than {tolerance} (bound {:.2} %)", 100.0 * off, 100.0 * bound);
    }
}
