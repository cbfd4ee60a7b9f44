//! The reference's indirect light (`bounces`, issue 16's truth): in a closed box whose every
//! wall emits L_e and reflects ρ, the radiance after N bounces is L_e (1 + ρ + … + ρ^(N+1)):
//! emission, the direct light ρ L_e (the enclosure's irradiance is π L_e), and one more power
//! of ρ per bounce; the geometric series' limit is L_e / (1 − ρ).

mod common;

use common::{Frame, render_on, renderer};
use glam::{Quat, Vec3};
use penumbra_gpu::GpuContext;
use penumbra_scene::{AreaLight, AreaShape, Camera, Light, LightKind, Material, Projection, Scene, shapes};

const EMISSION: f32 = 1.0;
const ALBEDO: f32 = 0.5;

/// A 2 m box seen from inside, its walls wound to face inward, every wall an emitter.
fn glowing_box() -> Scene {
    let mut mesh = shapes::cuboid(Vec3::ZERO, Vec3::ONE, Quat::IDENTITY).into_mesh("box", 0);
    mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    mesh.ws_normals.iter_mut().for_each(|n| *n = -*n);
    let mut scene = Scene { name: "glowing box".into(), ..Default::default() };
    scene.materials.push(Material { name: "wall".into(), base_color: Vec3::splat(ALBEDO), emission: Vec3::splat(EMISSION), double_sided: false, ..Default::default() });
    scene.meshes.push(mesh);
    scene.lights.push(Light { name: "walls".into(), kind: LightKind::Area(AreaLight { shape: AreaShape::Mesh, radiance: Vec3::splat(EMISSION), two_sided: false, mesh: 0 }) });
    let projection = Projection::Perspective { yfov: 1.2, aspect: None, znear: 0.01, zfar: Some(10.0) };
    scene.cameras.push(Camera::look_at("inside", Vec3::new(0.1, 0.2, 0.3), Vec3::new(-1.0, -0.5, -0.2), Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

#[test]
fn a_glowing_box_sums_the_geometric_series() {
    let gpu = GpuContext::new().unwrap();
    let scene = glowing_box();
    let r = renderer(&gpu, &scene, Frame::square(32, 3));
    for bounces in [0u32, 1, 3] {
        let n = bounces.to_string();
        let images = render_on(&r, "reference", &[("bounces", &n), ("bounce_samples", "64"), ("light_samples", "64")]);
        let mean = images.radiance.iter().map(|l| l.x as f64).sum::<f64>() / images.radiance.len() as f64;
        let expected: f64 = (0..=bounces + 1).map(|k| (ALBEDO as f64).powi(k as i32)).sum::<f64>() * EMISSION as f64;
        eprintln!("bounces {bounces}: mean radiance {mean:.4}, closed form {expected:.4}");
        assert!((mean / expected - 1.0).abs() < 0.01, "bounces {bounces}: {mean:.4} against {expected:.4}");
    }
}

#[test]
fn bounces_need_the_gbuffer_points() {
    let desc = penumbra::registry::find("reference").unwrap();
    let error = desc.parse(&common::sets(&[("bounces", "2"), ("points", "traced")])).unwrap_err().to_string();
    assert!(error.contains("points=gbuffer"), "{error}");
    assert!(desc.parse(&common::sets(&[("bounces", "2")])).is_ok());
}

/// `bounces=0` (the default) is the direct-only reference it always was: setting it changes
/// no bit of any output.
#[test]
fn zero_bounces_is_the_direct_reference_bit_for_bit() {
    let gpu = GpuContext::new().unwrap();
    let scene = penumbra_scene::builtin::by_name("cornell").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(24, 5));
    let (default, zero) = (render_on(&r, "reference", &[]), render_on(&r, "reference", &[("bounces", "0"), ("bounce_samples", "64")]));
    let bits = |images: &penumbra::FrameImages| {
        let radiance: Vec<u32> = images.radiance.iter().flat_map(|l| l.to_array()).map(f32::to_bits).collect();
        let visibility: Vec<u32> = images.visibility.iter().flatten().map(|s| s.to_bits()).collect();
        (radiance, visibility)
    };
    assert!(bits(&default) == bits(&zero), "bounces=0 changed the reference");
}
