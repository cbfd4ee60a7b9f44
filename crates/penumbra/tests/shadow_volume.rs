//! `shadow_volume` against the reference tracer (points=gbuffer), per pixel. Shadow volumes
//! are exact, so on every scene and counting mode they must agree with ray-traced hard shadows
//! up to the rasterisation of shadow edges and terminators. The issue asks for at most 0.1 %
//! of the pixels; on lavapipe the worst case is 0.02 % (3 of 16 384 pixels), so the bound is
//! 0.05 %, where a leak or a lost cap fails at once.

use glam::{Quat, Vec3};
use penumbra::{FrameImages, FrameSettings, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{Camera, Light, LightKind, Material, Projection, Scene, builtin};

const SIZE: u32 = 128;
/// The bound on misclassified foreground pixels, per light.
const MAX_MISCLASSIFIED: f64 = 0.0005;

fn sets(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// Renders one scene with several techniques (and parameter sets) on one renderer.
struct Bench<'a> {
    renderer: Renderer<'a>,
}

impl<'a> Bench<'a> {
    fn new(gpu: &'a GpuContext, scene: &'a Scene) -> Bench<'a> {
        let settings = FrameSettings { width: SIZE, height: SIZE, camera: 0, spp: 1, seed: 3 };
        Bench { renderer: Renderer::new(gpu, scene, &settings).unwrap() }
    }

    fn render(&self, technique: &str, params: &[(&str, &str)]) -> FrameImages {
        let mut t = penumbra::build_technique(technique, &sets(params), &self.renderer).unwrap();
        let frame = self.renderer.render(&mut t).unwrap();
        self.renderer.read_images(frame).unwrap()
    }

    /// The signed stencil count of every light (debug AOV `stencil`) and S_l.
    fn stencil(&self, params: &[(&str, &str)]) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
        let mut t = penumbra::build_technique("shadow_volume", &sets(params), &self.renderer).unwrap();
        let frame = self.renderer.render(&mut t).unwrap();
        let images = self.renderer.debug_aovs(&mut t, &["stencil"]).unwrap();
        let counts = images[0].channels.iter().filter(|(name, _)| name.starts_with("light")).map(|(_, c)| c.clone()).collect();
        (counts, self.renderer.read_images(frame).unwrap().visibility)
    }
}

/// Foreground pixels where |S − S_ref| > 0.5, as a fraction, worst light.
fn misclassified(technique: &FrameImages, reference: &FrameImages) -> f64 {
    let foreground: Vec<usize> = (0..reference.ws_position.len()).filter(|&i| reference.ws_position[i].is_some()).collect();
    assert!(foreground.len() > 1000, "only {} foreground pixels", foreground.len());
    reference
        .visibility
        .iter()
        .zip(&technique.visibility)
        .map(|(r, t)| foreground.iter().filter(|&&i| (r[i] - t[i]).abs() > 0.5).count() as f64 / foreground.len() as f64)
        .fold(0.0, f64::max)
}

/// Some shadow must be in view, or agreeing with the reference proves nothing.
fn assert_shadowed(reference: &FrameImages, name: &str) {
    for (l, s) in reference.visibility.iter().enumerate() {
        let shadowed = (0..s.len()).filter(|&i| reference.ws_position[i].is_some() && s[i] == 0.0).count();
        assert!(shadowed > 200, "{name}: light {l} shadows only {shadowed} pixels");
    }
}

fn with_lights(mut scene: Scene, name: &str, lights: Vec<LightKind>) -> Scene {
    scene.name = name.to_string();
    scene.lights = lights.into_iter().enumerate().map(|(i, kind)| Light { name: format!("light {i}"), kind }).collect();
    scene
}

fn sun(elevation: f32, azimuth: f32) -> LightKind {
    let (e, a) = (elevation.to_radians(), azimuth.to_radians());
    LightKind::Directional { ws_direction: -Vec3::new(e.cos() * a.cos(), e.sin(), e.cos() * a.sin()), irradiance: Vec3::splat(3.0) }
}

fn point(ws_position: Vec3) -> LightKind {
    LightKind::Point { ws_position, intensity: Vec3::splat(60.0) }
}

/// Cornell with its area light replaced by a point light at the light's centre (the emitter
/// quad stays, edge-on to the light, and casts nothing in either renderer).
fn cornell_point() -> Scene {
    let scene = builtin::by_name("cornell").unwrap();
    let LightKind::Area(ref area) = scene.lights[0].kind else { panic!("cornell has an area light") };
    let penumbra_scene::AreaShape::Rect { center, .. } = area.shape else { panic!("a rect light") };
    with_lights(scene.clone(), "cornell-point", vec![LightKind::Point { ws_position: center, intensity: Vec3::splat(0.3) }])
}

/// mesh-on-plane with the bunny flat-shaded: every triangle has its own three vertices, so
/// only welding makes it a closed mesh again.
fn flat_bunny() -> Scene {
    let mut scene = builtin::by_name("mesh-on-plane").unwrap();
    scene.name = "mesh-on-plane-flat".into();
    let bunny = scene.meshes.iter_mut().find(|m| m.name == "bunny").unwrap();
    shapes::flat_shade(bunny);
    scene
}

#[test]
fn every_mode_agrees_with_the_reference_on_closed_mesh_scenes_for_every_light_kind() {
    let gpu = GpuContext::new().unwrap();
    let plane_sphere = builtin::by_name("plane-sphere").unwrap();
    let bunny = builtin::by_name("mesh-on-plane").unwrap();
    let scenes = [
        plane_sphere.clone(),
        with_lights(plane_sphere, "plane-sphere-sun", vec![sun(40.0, -60.0)]),
        builtin::by_name("spot-room").unwrap(),
        cornell_point(),
        bunny.clone(),
        with_lights(bunny, "mesh-on-plane-sun", vec![sun(35.0, -30.0)]),
        flat_bunny(),
    ];
    let variants: &[&[(&str, &str)]] = &[
        &[("mode", "zpass")],
        &[("mode", "zfail")],
        &[("mode", "auto")],
        &[("mode", "zfail"), ("far", "clamp")],
        &[("mode", "auto"), ("extract", "cpu")],
    ];
    let mut failures = Vec::new();
    for scene in &scenes {
        let bench = Bench::new(&gpu, scene);
        let reference = bench.render("reference", &[]);
        assert_shadowed(&reference, &scene.name);
        for params in variants {
            let m = misclassified(&bench.render("shadow_volume", params), &reference);
            eprintln!("{:<20} {:<28} misclassified {:.4} %", scene.name, format!("{params:?}"), 100.0 * m);
            if m > MAX_MISCLASSIFIED {
                failures.push(format!("{} {params:?}: {:.3} %", scene.name, 100.0 * m));
            }
        }
    }
    assert!(failures.is_empty(), "over the {} % bound: {failures:#?}", 100.0 * MAX_MISCLASSIFIED);
}

fn material(scene: &mut Scene, name: &str, base_color: Vec3) -> usize {
    scene.materials.push(Material { name: name.into(), base_color, emission: Vec3::ZERO, double_sided: false });
    scene.materials.len() - 1
}

/// A 10 m ground and the given casters (grey), one light, a camera looking from `eye` to `target`.
fn test_scene(name: &str, casters: Vec<(&str, Geometry)>, light: LightKind, eye: Vec3, target: Vec3, znear: f32) -> Scene {
    let mut scene = Scene { name: name.into(), ..Default::default() };
    let ground = material(&mut scene, "ground", Vec3::splat(0.8));
    let grey = material(&mut scene, "caster", Vec3::splat(0.6));
    scene.meshes.push(shapes::plane(Vec3::ZERO, Vec3::Y, 10.0).into_mesh("ground", ground));
    for (mesh, geometry) in casters {
        scene.meshes.push(geometry.into_mesh(mesh, grey));
    }
    scene.lights.push(Light { name: "light".into(), kind: light });
    let projection = Projection::Perspective { yfov: 60f32.to_radians(), aspect: None, znear, zfar: Some(60.0) };
    scene.cameras.push(Camera::look_at("main", eye, target, Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// A 6 × 6 m roof 3 m up under a point light 8 m up.
fn roof() -> Vec<(&'static str, Geometry)> {
    vec![("roof", shapes::cuboid(Vec3::new(0.0, 3.0, 0.0), Vec3::new(3.0, 0.1, 3.0), Quat::IDENTITY))]
}

#[test]
fn with_the_camera_inside_a_volume_zfail_and_auto_stay_exact_and_zpass_fails() {
    let gpu = GpuContext::new().unwrap();
    // The eye under the roof, in its shadow, looking out past the shadow's edge.
    let scene = test_scene("camera-in-shadow", roof(), point(Vec3::new(0.0, 8.0, 0.0)), Vec3::new(0.0, 1.5, 2.0), Vec3::new(0.0, 0.0, 9.0), 0.1);
    let bench = Bench::new(&gpu, &scene);
    let reference = bench.render("reference", &[]);
    assert_shadowed(&reference, &scene.name);
    for mode in ["zfail", "auto"] {
        let m = misclassified(&bench.render("shadow_volume", &[("mode", mode)]), &reference);
        assert!(m <= MAX_MISCLASSIFIED, "mode={mode}: {:.3} % misclassified", 100.0 * m);
    }
    // z-pass counts volume faces between the eye and the surface; the face the eye entered
    // through lies behind it, so every count is off by one: shadow and light swap.
    let m = misclassified(&bench.render("shadow_volume", &[("mode", "zpass")]), &reference);
    eprintln!("camera in a volume: z-pass misclassifies {:.1} %", 100.0 * m);
    assert!(m > 0.5, "z-pass should fail with the eye inside a volume, misclassifies only {:.1} %", 100.0 * m);
}

#[test]
fn auto_is_exact_when_the_near_plane_cuts_a_volume_and_for_a_caster_behind_the_camera() {
    let gpu = GpuContext::new().unwrap();
    // The roof's shadow boundary at eye height runs along z ≈ 3.98; the eye sits just outside
    // it looking along it, so the 0.5 m near plane straddles the boundary.
    let near_cut = test_scene(
        "near-plane-cut",
        roof(),
        point(Vec3::new(0.0, 8.0, 0.0)),
        Vec3::new(3.0, 1.5, 4.05),
        Vec3::new(-3.0, 0.3, 4.05),
        0.5,
    );
    // A box behind the camera shadows the ground in front of it.
    let behind = test_scene(
        "caster-behind-camera",
        vec![("box", shapes::cuboid(Vec3::new(0.0, 2.5, 6.0), Vec3::splat(0.5), Quat::from_rotation_y(0.3)))],
        point(Vec3::new(0.0, 6.0, 12.0)),
        Vec3::new(0.0, 3.0, 4.0),
        Vec3::new(0.0, 0.0, -2.0),
        0.1,
    );
    for scene in [&near_cut, &behind] {
        let bench = Bench::new(&gpu, scene);
        let reference = bench.render("reference", &[]);
        assert_shadowed(&reference, &scene.name);
        for params in [&[("mode", "auto")][..], &[("mode", "auto"), ("far", "clamp")], &[("mode", "zfail")]] {
            let m = misclassified(&bench.render("shadow_volume", params), &reference);
            eprintln!("{:<22} {params:?}: {:.4} %", scene.name, 100.0 * m);
            assert!(m <= MAX_MISCLASSIFIED, "{} {params:?}: {:.3} % misclassified", scene.name, 100.0 * m);
        }
        // The first scene is a real test of auto: z-pass, which it must not pick there, fails.
        if scene.name == near_cut.name {
            let zpass = misclassified(&bench.render("shadow_volume", &[("mode", "zpass")]), &reference);
            eprintln!("near plane cutting a volume: z-pass misclassifies {:.2} %", 100.0 * zpass);
            assert!(zpass > 0.1, "the near plane should cut a volume here, so z-pass should fail");
        }
    }
}

/// A box on the ground without its face toward the light, and two boxes sharing a face.
fn open_casters() -> Vec<Scene> {
    let mut open_box = shapes::cuboid(Vec3::new(0.0, 0.75, 0.0), Vec3::splat(0.75), Quat::IDENTITY);
    // Drop the +X face (the light shines into the box through it).
    let centre = Vec3::new(0.0, 0.75, 0.0);
    open_box.triangles.retain(|t| {
        let mid = t.iter().map(|&i| open_box.ws_positions[i as usize]).sum::<Vec3>() / 3.0 - centre;
        mid.x < 0.7
    });
    assert_eq!(open_box.triangles.len(), 10);
    let a = shapes::cuboid(Vec3::new(-0.5, 0.5, 0.0), Vec3::splat(0.5), Quat::IDENTITY);
    let b = shapes::cuboid(Vec3::new(0.5, 0.5, 0.0), Vec3::splat(0.5), Quat::IDENTITY);
    let base = a.ws_positions.len() as u32;
    let two_boxes = Geometry {
        ws_normals: [a.ws_normals.clone(), b.ws_normals.clone()].concat(),
        ws_positions: [a.ws_positions, b.ws_positions].concat(),
        triangles: a.triangles.iter().copied().chain(b.triangles.iter().map(|t| t.map(|i| i + base))).collect(),
    };
    let (eye, target) = (Vec3::new(-1.5, 4.0, 6.0), Vec3::new(-1.5, 0.0, 0.0));
    vec![
        test_scene("open-box", vec![("open box", open_box)], point(Vec3::new(5.0, 2.5, 1.0)), eye, target, 0.1),
        test_scene("open-box-sun", vec![("open box", shapes::cuboid(centre, Vec3::splat(0.75), Quat::IDENTITY))], sun(30.0, 10.0), eye, target, 0.1),
        test_scene("two-boxes", vec![("two boxes", two_boxes)], point(Vec3::new(4.0, 4.0, 1.5)), eye, target, 0.1),
    ]
}

#[test]
fn open_and_non_manifold_casters_give_the_reference_shadow() {
    let gpu = GpuContext::new().unwrap();
    for scene in open_casters() {
        let bench = Bench::new(&gpu, &scene);
        let reference = bench.render("reference", &[]);
        assert_shadowed(&reference, &scene.name);
        for mode in ["zpass", "zfail", "auto"] {
            let m = misclassified(&bench.render("shadow_volume", &[("mode", mode)]), &reference);
            eprintln!("{:<12} mode={mode}: {:.4} %", scene.name, 100.0 * m);
            assert!(m <= MAX_MISCLASSIFIED, "{} mode={mode}: {:.3} % misclassified", scene.name, 100.0 * m);
        }
    }
}

#[test]
fn cpu_and_gpu_extraction_give_identical_stencil_images() {
    let gpu = GpuContext::new().unwrap();
    let scenes = [
        builtin::by_name("plane-sphere").unwrap(),
        builtin::by_name("mesh-on-plane").unwrap(),
        with_lights(builtin::by_name("spot-room").unwrap(), "spot-room-two", vec![point(Vec3::new(2.0, 3.5, -2.0)), sun(50.0, 20.0)]),
        test_scene("camera-in-shadow", roof(), point(Vec3::new(0.0, 8.0, 0.0)), Vec3::new(0.0, 1.5, 2.0), Vec3::new(0.0, 0.0, 9.0), 0.1),
        open_casters().remove(2),
    ];
    for scene in &scenes {
        let bench = Bench::new(&gpu, scene);
        for mode in ["zpass", "zfail", "auto"] {
            let (cpu, cpu_s) = bench.stencil(&[("mode", mode), ("extract", "cpu")]);
            let (gpu_counts, gpu_s) = bench.stencil(&[("mode", mode), ("extract", "gpu")]);
            assert_eq!(cpu.len(), scene.lights.len());
            let touched = cpu.iter().flatten().filter(|c| **c != 0.0).count();
            assert!(touched > 100, "{} mode={mode}: only {touched} pixels hold a count", scene.name);
            assert!(cpu == gpu_counts, "{} mode={mode}: CPU and GPU stencil counts differ", scene.name);
            assert_eq!(cpu_s, gpu_s, "{} mode={mode}", scene.name);
        }
    }
}

#[test]
fn each_of_many_lights_gets_its_own_count() {
    let gpu = GpuContext::new().unwrap();
    let lights = vec![
        point(Vec3::new(3.0, 6.0, 2.0)),
        sun(30.0, 160.0),
        LightKind::Spot {
            ws_position: Vec3::new(-3.0, 5.0, 3.0),
            ws_direction: Vec3::new(3.0, -5.0, -3.0).normalize(),
            intensity: Vec3::splat(80.0),
            inner_cone: 0.3,
            outer_cone: 0.5,
        },
    ];
    let scene = with_lights(builtin::by_name("plane-sphere").unwrap(), "plane-sphere-three", lights);
    let bench = Bench::new(&gpu, &scene);
    let reference = bench.render("reference", &[]);
    assert_shadowed(&reference, &scene.name);
    let images = bench.render("shadow_volume", &[]);
    assert_eq!(images.visibility.len(), 3);
    let m = misclassified(&images, &reference);
    assert!(m <= MAX_MISCLASSIFIED, "worst light: {:.3} % misclassified", 100.0 * m);
}

#[test]
fn an_orthographic_camera_clamps_depth_and_stays_exact() {
    let gpu = GpuContext::new().unwrap();
    let mut scene = builtin::by_name("plane-sphere").unwrap();
    let projection = Projection::Orthographic { xmag: 5.0, ymag: 5.0, znear: 0.1, zfar: 40.0 };
    scene.cameras[0] = Camera::look_at("main", Vec3::new(0.0, 8.0, 9.0), Vec3::new(-0.5, 0.5, 0.0), Vec3::Y, projection);
    let bench = Bench::new(&gpu, &scene);
    let reference = bench.render("reference", &[]);
    for mode in ["zpass", "zfail"] {
        let m = misclassified(&bench.render("shadow_volume", &[("mode", mode)]), &reference);
        assert!(m <= MAX_MISCLASSIFIED, "mode={mode}: {:.3} % misclassified", 100.0 * m);
    }
}

#[test]
fn debug_aovs_show_the_count_and_the_volumes_fill() {
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("plane-sphere").unwrap();
    let bench = Bench::new(&gpu, &scene);
    let mut t = penumbra::build_technique("shadow_volume", &[], &bench.renderer).unwrap();
    assert_eq!(t.desc.debug_aovs.iter().map(|a| a.name).collect::<Vec<_>>(), ["stencil", "volumes"]);
    let frame = bench.renderer.render(&mut t).unwrap();
    let s = bench.renderer.read_images(frame).unwrap().visibility.remove(0);
    let images = bench.renderer.debug_aovs(&mut t, &["stencil", "volumes"]).unwrap();
    let channel = |image: usize, name: &str| images[image].channels.iter().find(|(n, _)| n == name).unwrap().1.clone();
    // The count is 0 exactly where the frame is lit (or on background) and positive in shadow.
    let count = channel(0, "light0");
    for (c, s) in count.iter().zip(&s) {
        assert!(*c >= 0.0, "a negative count without z-pass failing");
        assert!(*s == 0.0 || *c == 0.0);
    }
    let fill = channel(1, "A");
    let touched = fill.iter().filter(|f| **f > 0.0).count();
    assert!(touched > count.iter().filter(|c| **c > 0.0).count(), "the volumes cover more than the shadow");
    assert!(channel(1, "G").iter().any(|g| *g > 0.5), "some wireframe is drawn");
}

/// Area lights are cast from their centre: a hard approximation of the soft reference, but a
/// caster's own faces that see part of the light (though not its centre) must stay lit.
#[test]
fn area_lights_from_their_centre_stay_close_to_the_soft_reference() {
    let gpu = GpuContext::new().unwrap();
    for (name, bound) in [("area-light", 0.008), ("cornell", 0.003)] {
        let scene = penumbra_scene::builtin::by_name(name).unwrap();
        let bench = Bench::new(&gpu, &scene);
        let reference = bench.render("reference", &[("light_samples", "64")]);
        let error = misclassified(&bench.render("shadow_volume", &[]), &reference);
        assert!(error < bound, "{name}: {:.3} % misclassified (bound {:.1} %)", error * 100.0, bound * 100.0);
    }
}
