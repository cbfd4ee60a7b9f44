//! `planar_projection` against the reference tracer: exact on planar receivers for directional,
//! point and spot lights; no anti-shadows; S_l = 1 on everything that is not a planar receiver.

use glam::{Quat, Vec3, Vec4};
use penumbra::planar_projection::receivers::{self, ReceiverSettings, Selection};
use penumbra::{FrameImages, FrameSettings, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::{Camera, Light, LightKind, Material, Projection, Scene, builtin, shapes};

/// At most this fraction of the planar-receiver pixels may disagree with the reference. Issue 6
/// asks for 0.1 %; the projection is exact up to float rounding at shadow edges (0 pixels of
/// ~40 000 on lavapipe), so the bound is 0.02 %, a few edge pixels of another rasterizer.
const MAX_MISCLASSIFIED_ON_RECEIVERS: f64 = 0.0002;

fn render(gpu: &GpuContext, scene: &Scene, width: u32, height: u32, technique: &str, sets: &[(&str, &str)]) -> FrameImages {
    let settings = FrameSettings { width, height, camera: 0, spp: 1, seed: 7 };
    let renderer = Renderer::new(gpu, scene, &settings).unwrap();
    let sets: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let mut technique = penumbra::build_technique(technique, &sets, &renderer).unwrap();
    let frame = renderer.render(&mut technique).unwrap();
    renderer.read_images(frame).unwrap()
}

struct SceneBuilder(Scene);

impl SceneBuilder {
    fn new(name: &str) -> SceneBuilder {
        SceneBuilder(Scene { name: name.to_string(), ..Default::default() })
    }

    fn mesh(&mut self, name: &str, geometry: shapes::Geometry, albedo: Vec3) -> &mut Self {
        self.0.materials.push(Material { name: name.to_string(), base_color: albedo, emission: Vec3::ZERO, double_sided: false });
        self.0.meshes.push(geometry.into_mesh(name, self.0.materials.len() - 1));
        self
    }

    fn light(&mut self, name: &str, kind: LightKind) -> &mut Self {
        self.0.lights.push(Light { name: name.to_string(), kind });
        self
    }

    fn camera(&mut self, ws_eye: Vec3, ws_target: Vec3) -> Scene {
        let projection = Projection::Perspective { yfov: 55f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(100.0) };
        self.0.cameras.push(Camera::look_at("main", ws_eye, ws_target, Vec3::Y, projection));
        penumbra_scene::validate::validate(std::mem::take(&mut self.0)).unwrap()
    }
}

fn ground(b: &mut SceneBuilder) -> &mut SceneBuilder {
    b.mesh("ground", shapes::plane(Vec3::ZERO, Vec3::Y, 6.0), Vec3::splat(0.8))
}

/// The built-in bunny (1.5 m tall, feet at y = 0), moved to `ws_offset`.
fn bunny(ws_offset: Vec3) -> shapes::Geometry {
    let scene = builtin::by_name("mesh-on-plane").unwrap();
    let mesh = scene.meshes.iter().find(|m| m.name == "bunny").unwrap();
    shapes::Geometry {
        ws_positions: mesh.ws_positions.iter().map(|&p| p + ws_offset).collect(),
        ws_normals: mesh.ws_normals.clone(),
        triangles: mesh.triangles.clone(),
    }
}

/// A ground plane and two walls with boxes, spheres (one above a box) and the bunny, lit by a
/// directional, a point and a spot light (one S_l each, compared in turn).
fn planar_scene() -> Scene {
    let mut b = SceneBuilder::new("planar receivers");
    ground(&mut b)
        .mesh("back wall", shapes::quad(Vec3::new(0.0, 2.0, -4.0), Vec3::X * 6.0, Vec3::Y * 2.0), Vec3::splat(0.7))
        .mesh("left wall", shapes::quad(Vec3::new(-5.0, 2.0, 1.0), Vec3::Z * -5.0, Vec3::Y * 2.0), Vec3::splat(0.7))
        .mesh("box", shapes::cuboid(Vec3::new(1.2, 0.6, -0.8), Vec3::splat(0.6), Quat::from_rotation_y(0.4)), Vec3::new(0.3, 0.45, 0.8))
        .mesh(
            "slab",
            shapes::cuboid(Vec3::new(-2.2, 0.75, 0.8), Vec3::new(0.4, 0.75, 0.9), Quat::from_rotation_y(-0.3)),
            Vec3::new(0.6, 0.6, 0.5),
        )
        .mesh("ball", shapes::uv_sphere(Vec3::new(0.8, 0.7, 1.8), 0.7, 48, 24), Vec3::new(0.8, 0.35, 0.25))
        .mesh("ball over the box", shapes::uv_sphere(Vec3::new(1.2, 1.75, -0.8), 0.35, 32, 16), Vec3::new(0.8, 0.6, 0.2))
        .mesh("bunny", bunny(Vec3::new(-1.5, 0.0, -2.2)), Vec3::new(0.8, 0.75, 0.7))
        .light("sun", LightKind::Directional { ws_direction: Vec3::new(-1.0, -0.75, -0.25).normalize(), irradiance: Vec3::splat(1.5) })
        .light("point", LightKind::Point { ws_position: Vec3::new(3.5, 3.5, 1.0), intensity: Vec3::splat(30.0) })
        .light(
            "spot",
            LightKind::Spot {
                ws_position: Vec3::new(-1.0, 4.5, 4.0),
                ws_direction: (Vec3::new(-1.5, 0.0, -2.0) - Vec3::new(-1.0, 4.5, 4.0)).normalize(),
                intensity: Vec3::splat(60.0),
                inner_cone: 25f32.to_radians(),
                outer_cone: 40f32.to_radians(),
            },
        )
        .camera(Vec3::new(5.5, 5.0, 6.5), Vec3::new(-1.0, 0.5, -1.0))
}

/// Pixels whose G-buffer point lies on one of the scene's auto-found planar receivers.
fn on_planar_receiver(scene: &Scene, images: &FrameImages) -> Vec<bool> {
    let settings = ReceiverSettings { angle_tolerance: 0.5f32.to_radians(), min_fraction: 0.05 };
    let planes: Vec<Vec4> = receivers::find_receivers(scene, &Selection::Auto, &settings).unwrap().iter().map(|r| r.ws_plane).collect();
    images
        .ws_position
        .iter()
        .zip(&images.ws_normal)
        .map(|(p, n)| {
            p.is_some_and(|p| planes.iter().any(|plane| plane.dot(p.extend(1.0)).abs() < 1e-3 && plane.truncate().dot(*n) > 0.999))
        })
        .collect()
}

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

    fn misclassified_fraction(&self) -> f64 {
        (self.false_lit + self.false_shadowed) as f64 / self.pixels.max(1) as f64
    }
}

#[test]
fn planar_receivers_match_the_reference_for_directional_point_and_spot_lights() {
    let gpu = GpuContext::new().unwrap();
    let scene = planar_scene();
    let planar = render(&gpu, &scene, 256, 192, "planar_projection", &[]);
    let reference = render(&gpu, &scene, 256, 192, "reference", &[]);
    let mask = on_planar_receiver(&scene, &planar);
    for (l, light) in scene.lights.iter().enumerate() {
        let a = Agreement::measure(&planar.visibility[l], &reference.visibility[l], &mask);
        eprintln!(
            "{}: {} receiver pixels, {} shadowed; {} false lit, {} false shadowed ({:.3} %)",
            light.name,
            a.pixels,
            a.shadowed,
            a.false_lit,
            a.false_shadowed,
            100.0 * a.misclassified_fraction()
        );
        assert!(a.pixels > 20_000 && a.shadowed > 500, "{}: the test must see receivers and shadows on them", light.name);
        assert!(
            a.misclassified_fraction() <= MAX_MISCLASSIFIED_ON_RECEIVERS,
            "{}: {:.3} % of the planar-receiver pixels disagree with the reference",
            light.name,
            100.0 * a.misclassified_fraction()
        );
    }
}

#[test]
fn everything_but_the_planar_receivers_keeps_the_unshadowed_term() {
    // The documented limitation: no shadows on curved surfaces (balls, bunny), which the
    // reference does shadow there.
    let gpu = GpuContext::new().unwrap();
    let scene = planar_scene();
    let planar = render(&gpu, &scene, 128, 96, "planar_projection", &[]);
    let none = render(&gpu, &scene, 128, 96, "none", &[]);
    let reference = render(&gpu, &scene, 128, 96, "reference", &[]);
    let mask = on_planar_receiver(&scene, &planar);
    let off_receivers: Vec<bool> = mask.iter().map(|m| !m).collect();
    for l in 0..scene.lights.len() {
        let differing = (0..mask.len()).filter(|&i| off_receivers[i] && planar.visibility[l][i] != none.visibility[l][i]).count();
        assert_eq!(differing, 0, "light {l}: off the receivers, S_l must be the unshadowed term");
        let missed = Agreement::measure(&planar.visibility[l], &reference.visibility[l], &off_receivers);
        eprintln!("light {l}: {} false-lit pixels off the planar receivers", missed.false_lit);
        assert!(missed.false_lit > 0, "light {l}: the curved surfaces' missing shadows must show");
    }
}

/// Planar projection and the reference on one small scene, and the planar-receiver mask.
fn planar_and_reference(scene: &Scene) -> (FrameImages, FrameImages, Vec<bool>) {
    let gpu = GpuContext::new().unwrap();
    let planar = render(&gpu, scene, 128, 128, "planar_projection", &[]);
    let reference = render(&gpu, scene, 128, 128, "reference", &[]);
    let mask = on_planar_receiver(scene, &planar);
    (planar, reference, mask)
}

#[test]
fn an_object_below_the_ground_casts_no_shadow_on_it() {
    let mut b = SceneBuilder::new("buried box");
    let scene = ground(&mut b)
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

/// A pillar taller than the point light beside it: its part above the light would project
/// onto the ground on the light's far side, which the camera looks at.
fn light_below_the_top() -> Scene {
    let mut b = SceneBuilder::new("light below the top");
    ground(&mut b)
        .mesh("pillar", shapes::cuboid(Vec3::new(-1.0, 2.0, 0.0), Vec3::new(0.3, 2.0, 0.3), Quat::IDENTITY), Vec3::splat(0.5))
        .light("point", LightKind::Point { ws_position: Vec3::new(0.5, 1.2, 0.0), intensity: Vec3::splat(20.0) })
        .camera(Vec3::new(3.0, 2.5, 0.5), Vec3::new(-1.0, 0.0, 0.0))
}

#[test]
fn a_light_below_the_top_of_an_object_casts_no_anti_shadow() {
    let scene = light_below_the_top();
    let (planar, reference, mask) = planar_and_reference(&scene);
    let ground = Agreement::measure(&planar.visibility[0], &reference.visibility[0], &mask);
    assert!(ground.shadowed > 300, "the pillar's real shadow must be in view");
    assert!(ground.misclassified_fraction() <= MAX_MISCLASSIFIED_ON_RECEIVERS, "{:.3} %", 100.0 * ground.misclassified_fraction());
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
    let scene = planar_scene();
    let all = render(&gpu, &scene, 96, 72, "planar_projection", &[]);
    let ground_only = render(&gpu, &scene, 96, 72, "planar_projection", &[("receivers", "ground")]);
    let none = render(&gpu, &scene, 96, 72, "none", &[]);
    for l in 0..scene.lights.len() {
        for i in 0..all.visibility[l].len() {
            let on_ground = all.ws_position[i].is_some_and(|p| p.y.abs() < 1e-4 && all.ws_normal[i].y > 0.999);
            let expected = if on_ground { all.visibility[l][i] } else { none.visibility[l][i] };
            assert_eq!(ground_only.visibility[l][i], expected, "light {l}, pixel {i}");
        }
    }
    let settings = FrameSettings { width: 32, height: 32, camera: 0, spp: 1, seed: 0 };
    let renderer = Renderer::new(&gpu, &scene, &settings).unwrap();
    let sets = [("receivers".to_string(), "ground,roof".to_string())];
    let e = penumbra::build_technique("planar_projection", &sets, &renderer).err().expect("an unknown mesh is an error");
    assert!(e.to_string().contains("no mesh 'roof'"), "{e}");
}

#[test]
fn more_receivers_than_stencil_ids_are_drawn_in_batches() {
    // 49 boxes of different heights: 295 planar receivers, two batches of 8-bit stencil ids.
    let mut b = SceneBuilder::new("box field");
    ground(&mut b);
    for i in 0..49 {
        let (x, z) = ((i % 7) as f32 - 3.0, (i / 7) as f32 - 3.0);
        let half_height = 0.2 + 0.05 * ((i * 5) % 7) as f32;
        let geometry =
            shapes::cuboid(Vec3::new(x, half_height, z), Vec3::new(0.3, half_height, 0.3), Quat::from_rotation_y(0.1 * i as f32));
        b.mesh(&format!("box {i}"), geometry, Vec3::splat(0.6));
    }
    let scene = b
        .light("sun", LightKind::Directional { ws_direction: Vec3::new(-1.0, -0.6, -0.4).normalize(), irradiance: Vec3::splat(2.0) })
        .camera(Vec3::new(4.0, 6.0, 6.0), Vec3::new(0.0, 0.0, 0.0));
    let settings = ReceiverSettings { angle_tolerance: 0.5f32.to_radians(), min_fraction: 0.05 };
    assert_eq!(receivers::find_receivers(&scene, &Selection::Auto, &settings).unwrap().len(), 1 + 49 * 6);
    let (planar, reference, mask) = planar_and_reference(&scene);
    let a = Agreement::measure(&planar.visibility[0], &reference.visibility[0], &mask);
    eprintln!("{} receiver pixels, {} shadowed, {:.3} % misclassified", a.pixels, a.shadowed, 100.0 * a.misclassified_fraction());
    assert!(a.shadowed > 1_000);
    assert!(a.misclassified_fraction() <= MAX_MISCLASSIFIED_ON_RECEIVERS, "{:.3} %", 100.0 * a.misclassified_fraction());
}
