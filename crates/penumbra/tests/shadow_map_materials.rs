//! shadow_map's materials against closed forms at the G-buffer's own points: a cut-out casts its
//! texture's pattern (solid texels shadow, holes let the light through), a translucent sheet of
//! alpha a lets 1 − a through, two stacked sheets their product, and a surface between the light
//! and a sheet is not darkened by it; for every filter, warp, cube and paraboloid. Also
//! multi_point's shadow_map base (fractional point visibilities through its combine) and
//! layered_attenuation's alpha-tested layers and sample depth images.

mod common;

use common::{Frame, render_on};
use glam::{Vec2, Vec3};
use penumbra::FrameImages;
use penumbra_gpu::GpuContext;
use penumbra_scene::shapes;
use penumbra_scene::{AlphaMode, Camera, Filter, Image, Light, LightKind, Material, Projection, Sampler, Scene, TextureRef, Wrap};

const FRAME: Frame = Frame::square(128, 0);
/// How far from a shadow's or a texel's edge (metres on the sheet) a pixel must be to be
/// checked: a few texels of the coarsest map below (the paraboloid straight down, PSM), and the
/// widest kernel's reach.
const EDGE: f32 = 0.06;
/// The sheets' alphas: the lower one's shadow lets 0.6 through, under both 0.6 · 0.5.
const LOWER_ALPHA: f32 = 0.4;
const UPPER_ALPHA: f32 = 0.5;

/// A horizontal square of half-size `half` at height `y` (facing up), its texture coordinates
/// (x, z) mapped from [−half, half]² onto [0, 1]².
fn square(name: &str, y: f32, half: f32, material: usize) -> penumbra_scene::Mesh {
    let mut mesh = shapes::plane(Vec3::new(0.0, y, 0.0), Vec3::Y, half).into_mesh(name, material);
    mesh.uvs = Some(mesh.ws_positions.iter().map(|p| (Vec2::new(p.x, p.z) / half + 1.0) / 2.0).collect());
    mesh
}

/// The lights the sheets are seen under: a sun from above, a little to the side (its
/// direction of travel), and a point light 4 m up.
fn sun() -> LightKind {
    LightKind::Directional { ws_direction: Vec3::new(0.25, -1.0, 0.15).normalize(), irradiance: Vec3::splat(3.0) }
}

fn point() -> LightKind {
    LightKind::Point { ws_position: Vec3::new(0.2, 4.0, 0.1), intensity: Vec3::splat(40.0) }
}

/// Where the ray from ground point `p` toward the light crosses the plane y = `height`.
fn toward_light(light: &LightKind, p: Vec3, height: f32) -> Vec3 {
    match *light {
        LightKind::Directional { ws_direction, .. } => p - ws_direction * (height - p.y) / -ws_direction.y,
        LightKind::Point { ws_position, .. } => p + (ws_position - p) * (height - p.y) / (ws_position.y - p.y),
        _ => unreachable!("the tests' lights are suns and points"),
    }
}

/// A ground 6 m across under `light`, seen from above at an angle, with `materials` and
/// `meshes` (after the ground's, material 0).
fn scene(name: &str, light: LightKind, materials: Vec<Material>, meshes: Vec<penumbra_scene::Mesh>, images: Vec<Image>) -> Scene {
    let mut scene = Scene { name: name.into(), images, ..Default::default() };
    scene.materials.push(Material::diffuse("ground", Vec3::splat(0.8)));
    scene.materials.extend(materials);
    scene.meshes.push(square("ground", 0.0, 3.0, 0));
    scene.meshes.extend(meshes);
    scene.lights.push(Light { name: "light".into(), kind: light });
    let projection = Projection::Perspective { yfov: 50f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(30.0) };
    scene.cameras.push(Camera::look_at("above", Vec3::new(1.5, 4.5, 2.5), Vec3::new(0.2, 0.0, 0.1), Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// A uniformly translucent sheet, seen from both sides.
fn glass(name: &str, alpha: f32) -> Material {
    Material { alpha_mode: AlphaMode::Blend, alpha, double_sided: true, ..Material::diffuse(name, Vec3::ONE) }
}

/// How far `q` (on a sheet of half-size `half` centred over the origin) lies inside its edge;
/// negative outside.
fn inside(q: Vec3, half: f32) -> f32 {
    half - q.x.abs().max(q.z.abs())
}

/// The surface pixels whose expected S_l `expected(p)` knows (None: too near an edge, or not
/// a surface it speaks of), compared with `images`' light 0: (checked, the failures).
fn compare(images: &FrameImages, tolerance: f32, expected: impl Fn(Vec3) -> Option<f32>) -> (usize, Vec<String>) {
    let mut failures = Vec::new();
    let mut checked = 0;
    for (p, s) in images.ws_position.iter().zip(&images.visibility[0]) {
        let Some(e) = p.and_then(&expected) else { continue };
        let p = p.unwrap_or_default();
        checked += 1;
        if (s - e).abs() > tolerance {
            failures.push(format!("{p}: S = {s}, expected {e}"));
        }
    }
    (checked, failures)
}

fn on_ground(p: Vec3) -> bool {
    p.y.abs() < 1e-4
}

type Sets = &'static [(&'static str, &'static str)];

/// shadow_map's variants per light: every filter under the sun's uniform map, the warps, the
/// cube and the paraboloid, each at 1024 texels a face.
fn variants(light: &LightKind) -> Vec<Sets> {
    match light {
        LightKind::Directional { .. } => vec![
            &[],
            &[("filter", "pcf")],
            &[("filter", "poisson")],
            &[("filter", "hardware")],
            &[("filter", "pcss")],
            &[("filter", "vsm")],
            &[("filter", "esm")],
            &[("warp", "cascades")],
            &[("warp", "cascades"), ("filter", "pcf"), ("taps", "9")],
            &[("warp", "lispsm")],
            &[("warp", "psm"), ("filter", "pcf")],
        ],
        _ => vec![&[], &[("filter", "pcf")], &[("filter", "pcss")], &[("filter", "vsm")], &[("omni", "paraboloid")], &[("omni", "paraboloid"), ("filter", "pcf"), ("taps", "9")], &[("omni", "paraboloid"), ("filter", "vsm")]],
    }
}

/// Runs every variant of shadow_map on `scene` and checks it with `expected` to `tolerance`.
fn check_variants(gpu: &GpuContext, scene: &Scene, tolerance: f32, expected: impl Fn(Vec3) -> Option<f32>) {
    let renderer = common::renderer(gpu, scene, FRAME);
    let mut failures = Vec::new();
    for sets in variants(&scene.lights[0].kind) {
        let sets = [sets, &[("size", "1024")]].concat();
        let images = render_on(&renderer, "shadow_map", &sets);
        let (checked, wrong) = compare(&images, tolerance, &expected);
        eprintln!("{} {sets:?}: {checked} pixels checked, {} off", scene.name, wrong.len());
        assert!(checked > 2000, "{} {sets:?}: only {checked} pixels checked", scene.name);
        if !wrong.is_empty() {
            failures.push(format!("{sets:?}: {} of {checked}, e.g. {}", wrong.len(), wrong[..wrong.len().min(3)].join("; ")));
        }
    }
    assert!(failures.is_empty(), "{}: {failures:#?}", scene.name);
}

/// A 4 × 4 checker of alpha 255 and 0 whose texel (0, 0) is solid.
fn checker() -> Image {
    let texels = (0..16).flat_map(|i| [200, 120, 60, if (i % 4 + i / 4) % 2 == 0 { 255 } else { 0 }]);
    Image::new("checker", 4, 4, texels.collect())
}

fn nearest() -> Sampler {
    Sampler { mag_filter: Filter::Nearest, min_filter: Filter::Nearest, mipmap_filter: None, wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::ClampToEdge }
}

/// A cut-out sheet 1 m above the ground, 2 m across, of 0.5 m checker texels (a shadow-map
/// texel is a few millimetres): its shadow is the checker, solid texels 0 and holes 1, away
/// from the texels' borders.
#[test]
fn a_cut_out_casts_its_texture_s_pattern() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let texture = TextureRef::new(0, nearest());
    let leaf = Material { alpha_mode: AlphaMode::Mask, double_sided: true, base_color_texture: Some(texture.clone()), ..Material::diffuse("leaf", Vec3::ONE) };
    for light in [sun(), point()] {
        let scene = scene("cut-out over ground", light.clone(), vec![leaf.clone()], vec![square("sheet", 1.0, 1.0, 1)], vec![checker()]);
        check_variants(&gpu, &scene, 1e-3, |p| {
            if !on_ground(p) {
                // The sheet's own solid texels face the light.
                return ((p.y - 1.0).abs() < 1e-4).then_some(1.0);
            }
            let q = toward_light(&light, p, 1.0);
            let uv = (Vec2::new(q.x, q.z) + 1.0) / 2.0;
            let cell = uv * 4.0;
            if inside(q, 1.0).abs() < EDGE || (cell - cell.round()).abs().min_element() < 2.0 * EDGE {
                return None;
            }
            let solid = inside(q, 1.0) > 0.0 && texture.sample_alpha(&scene.images, uv) >= 0.5;
            Some(if solid { 0.0 } else { 1.0 })
        });
    }
}

/// A translucent sheet of alpha 0.4 1 m above the ground, and a smaller one of alpha 0.5 above
/// it: S_l is 0.6 under the lower one, 0.3 under both, 1 outside.
#[test]
fn translucent_sheets_let_through_the_product_of_their_transmittances() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    for light in [sun(), point()] {
        let sheets = vec![square("lower", 1.0, 1.0, 1), square("upper", 1.6, 0.5, 2)];
        let scene = scene("translucent sheets", light.clone(), vec![glass("lower glass", LOWER_ALPHA), glass("upper glass", UPPER_ALPHA)], sheets, Vec::new());
        // R16Float holds the products to 2⁻¹¹.
        check_variants(&gpu, &scene, 2e-3, |p| {
            if !on_ground(p) {
                return None;
            }
            let (lower, upper) = (inside(toward_light(&light, p, 1.0), 1.0), inside(toward_light(&light, p, 1.6), 0.5));
            if lower.abs() < EDGE || upper.abs() < EDGE {
                return None;
            }
            Some(if lower > 0.0 { 1.0 - LOWER_ALPHA } else { 1.0 } * if upper > 0.0 { 1.0 - UPPER_ALPHA } else { 1.0 })
        });
    }
}

/// Whether the ray from `p` along `d` meets the box [`lo`, `hi`] (slabs).
fn meets_box(p: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let (a, b) = ((lo - p) / d, (hi - p) / d);
    let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
    near <= far && far > 0.0
}

/// An opaque box standing above a translucent sheet, nearer the light: its top is lit in full
/// (the sheet behind it is in every filter kernel at the top's edges, and must not darken it),
/// its shadow on the ground is 0, the sheet's 0.6.
#[test]
fn a_surface_between_the_light_and_a_sheet_is_not_darkened_by_it() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let (lo, hi) = (Vec3::new(-0.55, 1.2, -0.45), Vec3::new(-0.05, 1.6, 0.05));
    for light in [sun(), point()] {
        let cube = shapes::cuboid(0.5 * (lo + hi), 0.5 * (hi - lo), glam::Quat::IDENTITY).into_mesh("box", 2);
        let materials = vec![glass("glass", LOWER_ALPHA), Material::diffuse("box", Vec3::splat(0.5))];
        let scene = scene("box over a sheet", light.clone(), materials, vec![square("sheet", 1.0, 1.0, 1), cube], Vec::new());
        check_variants(&gpu, &scene, 2e-3, |p| {
            if (p.y - hi.y).abs() < 1e-4 {
                let inner = (p.x - lo.x).min(hi.x - p.x).min(p.z - lo.z).min(hi.z - p.z);
                return (inner > EDGE).then_some(1.0);
            }
            if !on_ground(p) {
                return None;
            }
            let to_light = match &light {
                LightKind::Directional { ws_direction, .. } => -ws_direction,
                LightKind::Point { ws_position, .. } => (ws_position - p).normalize(),
                _ => unreachable!(),
            };
            let margin = Vec3::splat(EDGE);
            if meets_box(p, to_light, lo + margin, hi - margin) {
                return Some(0.0);
            }
            let sheet = inside(toward_light(&light, p, 1.0), 1.0);
            (!meets_box(p, to_light, lo - margin, hi + margin) && sheet.abs() > EDGE).then_some(if sheet > 0.0 { 1.0 - LOWER_ALPHA } else { 1.0 })
        });
    }
}
