//! The GPU frame against closed forms: with technique `none`, every ground pixel's radiance must
//! equal ρ/π · E from `penumbra_scene::radiometry` at the very surface point the G-buffer holds,
//! for each kind of light. This ties common/lights.wgsl to its Rust twin.

mod common;

use common::Frame;
use glam::{Mat4, Vec3};
use penumbra_gpu::GpuContext;
use penumbra_scene::radiometry::{area_light_irradiance, lambertian_radiance, punctual_irradiance};
use penumbra_scene::{AreaLight, AreaShape, Camera, Light, LightKind, Material, Mesh, Projection, Scene};

const SIZE: u32 = 96;
const ALBEDO: Vec3 = Vec3::new(0.8, 0.6, 0.4);

fn quad(name: &str, corners: [Vec3; 4], material: usize) -> Mesh {
    let n = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize();
    Mesh {
        name: name.into(),
        ws_positions: corners.to_vec(),
        ws_normals: vec![n; 4],
        uvs: None,
        lightmap_uvs: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material,
    }
}

/// A 10×10 ground (normal +Y) seen from above, plus the given lights and extra meshes.
fn scene_with(lights: Vec<Light>, extra_meshes: Vec<Mesh>) -> Scene {
    let ground = quad(
        "ground",
        [Vec3::new(-5.0, 0.0, 5.0), Vec3::new(5.0, 0.0, 5.0), Vec3::new(5.0, 0.0, -5.0), Vec3::new(-5.0, 0.0, -5.0)],
        0,
    );
    let mut meshes = vec![ground];
    meshes.extend(extra_meshes);
    let camera = Camera {
        name: "top".into(),
        world_from_camera: Mat4::look_at_rh(Vec3::new(0.3, 9.0, 6.0), Vec3::ZERO, Vec3::Y).inverse(),
        projection: Projection::Perspective { yfov: 0.9, aspect: None, znear: 0.1, zfar: None },
    };
    Scene {
        name: "closed-form".into(),
        meshes,
        materials: vec![
            Material { name: "ground".into(), base_color: ALBEDO, emission: Vec3::ZERO, double_sided: false, ..Default::default() },
            Material { name: "emitter".into(), base_color: Vec3::ZERO, emission: Vec3::splat(5.0), double_sided: false, ..Default::default() },
        ],
        lights,
        cameras: vec![camera],
        ambient: Vec3::ZERO,
        images: Vec::new(),
    }
}

/// Renders with `none` and checks every ground pixel against `expected(point, normal)`.
fn check(scene: &Scene, expected: impl Fn(Vec3, Vec3) -> Vec3) {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let images = common::render(&gpu, scene, Frame::square(SIZE, 0), "none", &[]);
    let mut checked = 0;
    let mut worst = 0.0f32;
    for (i, p) in images.ws_position.iter().enumerate() {
        let Some(p) = p else { continue };
        if p.y.abs() > 1e-4 {
            continue; // not the ground (an emitter)
        }
        let n = images.ws_normal[i];
        assert!((n - Vec3::Y).length() < 1e-5, "ground normal {n}");
        let want = expected(*p, n);
        let got = images.radiance[i];
        // 0.5 % relative, with a floor for the nearly black pixels at grazing angles.
        let err = ((got - want).abs() / want.max(Vec3::splat(1e-3))).max_element();
        worst = worst.max(err);
        assert!(err < 5e-3, "pixel {i} at {p}: GPU {got} vs closed form {want}");
        checked += 1;
    }
    assert!(checked > (SIZE * SIZE / 3) as usize, "only {checked} ground pixels");
    eprintln!("{} ground pixels, worst relative error {worst:.2e}", checked);
}

fn punctual(kind: LightKind) {
    let scene = scene_with(vec![Light { name: "light".into(), kind: kind.clone() }], vec![]);
    check(&scene, |p, n| lambertian_radiance(ALBEDO, punctual_irradiance(&kind, p, n).unwrap()));
}

#[test]
fn point_light_radiance_is_rho_over_pi_i_cos_over_r2() {
    punctual(LightKind::Point { ws_position: Vec3::new(1.0, 3.0, -0.5), intensity: Vec3::new(30.0, 20.0, 10.0) });
}

#[test]
fn directional_light_radiance_is_rho_over_pi_e_cos() {
    let ws_direction = Vec3::new(0.3, -1.0, 0.2).normalize();
    punctual(LightKind::Directional { ws_direction, irradiance: Vec3::new(2.0, 1.5, 1.0) });
}

#[test]
fn spot_light_follows_the_gltf_cone() {
    punctual(LightKind::Spot {
        ws_position: Vec3::new(0.0, 3.0, 0.0),
        ws_direction: Vec3::new(0.2, -1.0, 0.1).normalize(),
        intensity: Vec3::splat(40.0),
        inner_cone: 0.3,
        outer_cone: 0.6,
    });
}

fn area(shape: AreaShape, two_sided: bool, mesh: Mesh) {
    let light = AreaLight { shape, radiance: Vec3::new(5.0, 4.0, 3.0), two_sided, mesh: 1 };
    let scene = scene_with(vec![Light { name: "area".into(), kind: LightKind::Area(light.clone()) }], vec![mesh]);
    let emitter = scene.meshes[1].clone();
    check(&scene, |p, n| lambertian_radiance(ALBEDO, area_light_irradiance(&light, &emitter, p, n)));
}

/// A small emitter mesh far outside the view, so it does not hide ground pixels.
fn offscreen_marker() -> Mesh {
    quad("marker", [Vec3::new(50.0, 1.0, 50.0), Vec3::new(51.0, 1.0, 50.0), Vec3::new(51.0, 1.0, 49.0), Vec3::new(50.0, 1.0, 49.0)], 1)
}

#[test]
fn rectangle_light_matches_lamberts_formula_across_its_horizon() {
    // Tilted and low, so part of the ground sees it cut by its own horizon.
    let shape = AreaShape::Rect { center: Vec3::new(0.5, 0.6, 0.0), u_half: Vec3::new(0.0, 0.4, 0.0), v_half: Vec3::new(0.0, 0.0, 0.7) };
    area(shape, true, offscreen_marker());
}

#[test]
fn disk_and_sphere_lights_match_their_polygon_forms() {
    area(AreaShape::Disk { center: Vec3::new(-0.5, 1.0, 0.5), normal: Vec3::new(0.3, -1.0, 0.0).normalize(), radius: 0.5 }, false, offscreen_marker());
    area(AreaShape::Sphere { center: Vec3::new(0.0, 0.7, 0.0), radius: 0.4 }, false, offscreen_marker());
}

#[test]
fn emissive_mesh_light_sums_its_triangles() {
    // A one-sided triangle pair facing down over the ground (emits toward -Y).
    let emitter = quad(
        "emitter",
        [Vec3::new(-0.5, 1.5, -0.5), Vec3::new(0.5, 1.5, -0.5), Vec3::new(0.5, 1.2, 0.5), Vec3::new(-0.5, 1.2, 0.5)],
        1,
    );
    area(AreaShape::Mesh, false, emitter);
}
