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
use penumbra_scene::{AlphaMode, AreaLight, AreaShape, Camera, Filter, Image, Light, LightKind, Material, Projection, Sampler, Scene, TextureRef, Wrap};

const FRAME: Frame = Frame::square(128, 0);
/// How far from a shadow's or a texel's edge (metres on the sheet) a pixel must be to be
/// checked, for maps of 1024 texels a face: a few texels of the coarsest map below (the
/// paraboloid straight down, PSM), and the widest kernel's reach.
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

/// A 20 cm square area light where the point light is, facing down.
fn rect() -> AreaShape {
    AreaShape::Rect { center: Vec3::new(0.2, 4.0, 0.1), u_half: Vec3::X * 0.1, v_half: Vec3::Z * 0.1 }
}

/// The rect's corners as point lights: a ground point sees all of the light through one texel
/// or pane when each corner's ray crosses it (the emitter is convex, the sheet's texels too).
fn corners() -> Vec<LightKind> {
    let AreaShape::Rect { center, u_half, v_half } = rect() else { unreachable!() };
    [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)].map(|(a, b)| LightKind::Point { ws_position: center + a * u_half + b * v_half, intensity: Vec3::ONE }).to_vec()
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
fn scene(name: &str, mut light: LightKind, materials: Vec<Material>, meshes: Vec<penumbra_scene::Mesh>, images: Vec<Image>) -> Scene {
    let mut scene = Scene { name: name.into(), images, ..Default::default() };
    scene.materials.push(Material::diffuse("ground", Vec3::splat(0.8)));
    scene.materials.extend(materials);
    scene.meshes.push(square("ground", 0.0, 3.0, 0));
    scene.meshes.extend(meshes);
    if let LightKind::Area(area) = &mut light {
        area.mesh = scene.meshes.len();
    }
    if let LightKind::Area(area) = &light {
        let emitter = Material { emission: area.radiance, base_color: Vec3::ZERO, ..Material::diffuse("emitter", Vec3::ZERO) };
        let (ws_positions, ws_normals, triangles) = shapes::area_light_mesh(&area.shape);
        scene.materials.push(emitter);
        scene.meshes.push(shapes::Geometry { ws_positions, ws_normals, triangles }.into_mesh("emitter", scene.materials.len() - 1));
    }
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
/// cube and the paraboloid.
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

/// Runs every variant of shadow_map with faces of `size` texels on `scene` and checks it with
/// `expected` to `tolerance`.
fn check_variants(gpu: &GpuContext, scene: &Scene, size: &str, tolerance: f32, expected: impl Fn(Vec3) -> Option<f32>) {
    let renderer = common::renderer(gpu, scene, FRAME);
    let mut failures = Vec::new();
    for sets in variants(&scene.lights[0].kind) {
        let sets = [sets, &[("size", size)]].concat();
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

/// What reaches ground point `p` from `lights` (points or a sun, or an area light's corners)
/// through the checker sheet: 0 where every light's ray meets a solid texel, 1 where each
/// passes a hole or beside the sheet; None near a texel's or the sheet's edge, or where the
/// rays disagree.
fn through_checker(scene: &Scene, lights: &[LightKind], p: Vec3) -> Option<f32> {
    let texture = scene.materials[1].base_color_texture.as_ref()?;
    let answers: Option<Vec<bool>> = lights
        .iter()
        .map(|light| {
            let q = toward_light(light, p, 1.0);
            let uv = (Vec2::new(q.x, q.z) + 1.0) / 2.0;
            let cell = uv * 4.0;
            let clear = on_ground(p) && inside(q, 1.0).abs() > EDGE && (cell - cell.round()).abs().min_element() > 2.0 * EDGE;
            clear.then(|| inside(q, 1.0) > 0.0 && texture.sample_alpha(&scene.images, uv) >= 0.5)
        })
        .collect();
    let answers = answers?;
    answers.iter().all(|&a| a == answers[0]).then_some(if answers[0] { 0.0 } else { 1.0 })
}

/// What reaches ground point `p` from `lights` through the two translucent sheets (0.6 under
/// the lower, 0.3 under both), None near their edges or where the rays disagree.
fn through_sheets(lights: &[LightKind], p: Vec3) -> Option<f32> {
    let answers: Option<Vec<f32>> = lights
        .iter()
        .map(|light| {
            let (lower, upper) = (inside(toward_light(light, p, 1.0), 1.0), inside(toward_light(light, p, 1.6), 0.5));
            (on_ground(p) && lower.abs() > EDGE && upper.abs() > EDGE)
                .then_some(if lower > 0.0 { 1.0 - LOWER_ALPHA } else { 1.0 } * if upper > 0.0 { 1.0 - UPPER_ALPHA } else { 1.0 })
        })
        .collect();
    let answers = answers?;
    answers.iter().all(|&a| a == answers[0]).then_some(answers[0])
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
    for light in [sun(), point()] {
        let scene = cut_out_scene(light.clone());
        check_variants(&gpu, &scene, "1024", 1e-3, |p| {
            if !on_ground(p) {
                // The sheet's own solid texels face the light.
                return ((p.y - 1.0).abs() < 1e-4).then_some(1.0);
            }
            through_checker(&scene, std::slice::from_ref(&light), p)
        });
    }
}

/// A translucent sheet of alpha 0.4 1 m above the ground, and a smaller one of alpha 0.5 above
/// it: S_l is 0.6 under the lower one, 0.3 under both, 1 outside.
#[test]
fn translucent_sheets_let_through_the_product_of_their_transmittances() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    for light in [sun(), point()] {
        // R16Float holds the products to 2⁻¹¹.
        check_variants(&gpu, &sheets_scene(light.clone()), "1024", 2e-3, |p| through_sheets(std::slice::from_ref(&light), p));
    }
}

/// Whether the ray from `p` along `d` meets the box [`lo`, `hi`] (slabs).
fn meets_box(p: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let (a, b) = ((lo - p) / d, (hi - p) / d);
    let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
    near <= far && far > 0.0
}

/// An opaque box standing above a translucent sheet, nearer the light: its top is lit in full
/// to its edges (where the filter kernels reach past it, onto texels whose opaque depth is the
/// ground's, behind the sheet, and must not darken it: coarse maps of 512 texels widen that
/// band), its shadow on the ground is 0, the sheet's 0.6.
#[test]
fn a_surface_between_the_light_and_a_sheet_is_not_darkened_by_it() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let (lo, hi) = (Vec3::new(-0.55, 1.2, -0.45), Vec3::new(-0.05, 1.6, 0.05));
    let edge = 2.0 * EDGE;
    for light in [sun(), point()] {
        let cube = shapes::cuboid(0.5 * (lo + hi), 0.5 * (hi - lo), glam::Quat::IDENTITY).into_mesh("box", 2);
        let materials = vec![glass("glass", LOWER_ALPHA), Material::diffuse("box", Vec3::splat(0.5))];
        let scene = scene("box over a sheet", light.clone(), materials, vec![square("sheet", 1.0, 1.0, 1), cube], Vec::new());
        check_variants(&gpu, &scene, "512", 2e-3, |p| {
            if (p.y - hi.y).abs() < 1e-4 {
                let inner = (p.x - lo.x).min(hi.x - p.x).min(p.z - lo.z).min(hi.z - p.z);
                return (inner > 0.003).then_some(1.0);
            }
            if !on_ground(p) {
                return None;
            }
            let to_light = match &light {
                LightKind::Directional { ws_direction, .. } => -ws_direction,
                LightKind::Point { ws_position, .. } => (ws_position - p).normalize(),
                _ => unreachable!(),
            };
            let margin = Vec3::splat(edge);
            if meets_box(p, to_light, lo + margin, hi - margin) {
                return Some(0.0);
            }
            let sheet = inside(toward_light(&light, p, 1.0), 1.0);
            (!meets_box(p, to_light, lo - margin, hi + margin) && sheet.abs() > edge).then_some(if sheet > 0.0 { 1.0 - LOWER_ALPHA } else { 1.0 })
        });
    }
}

fn area_light() -> LightKind {
    LightKind::Area(AreaLight { shape: rect(), radiance: Vec3::splat(50.0), two_sided: false, mesh: 0 })
}

fn cut_out_scene(light: LightKind) -> Scene {
    let leaf = Material {
        alpha_mode: AlphaMode::Mask,
        double_sided: true,
        base_color_texture: Some(TextureRef::new(0, nearest())),
        ..Material::diffuse("leaf", Vec3::ONE)
    };
    scene("cut-out over ground", light, vec![leaf], vec![square("sheet", 1.0, 1.0, 1)], vec![checker()])
}

fn sheets_scene(light: LightKind) -> Scene {
    let sheets = vec![square("lower", 1.0, 1.0, 1), square("upper", 1.6, 0.5, 2)];
    scene("translucent sheets", light, vec![glass("lower glass", LOWER_ALPHA), glass("upper glass", UPPER_ALPHA)], sheets, Vec::new())
}

/// Checks one frame of `technique` against `expected` (where the whole area light takes one
/// answer) to `tolerance`.
fn check_area(gpu: &GpuContext, scene: &Scene, technique: &str, sets: &[(&str, &str)], tolerance: f32, expected: impl Fn(Vec3) -> Option<f32>) {
    let images = common::render(gpu, scene, FRAME, technique, sets);
    let (checked, wrong) = compare(&images, tolerance, expected);
    eprintln!("{} {technique} {sets:?}: {checked} pixels checked, {} off", scene.name, wrong.len());
    assert!(checked > 2000, "{} {technique}: only {checked} pixels checked", scene.name);
    assert!(wrong.is_empty(), "{} {technique} {sets:?}: {} of {checked} off, e.g. {:?}", scene.name, wrong.len(), &wrong[..wrong.len().min(3)]);
}

/// multi_point over shadow maps: each point's shadow map honours the materials (the light set
/// shares the scene's textures), and its combine keeps fractional point visibilities
/// (Σ w V / Σ w): under the area light the cut-out's shadow is 0 and 1 where the whole light
/// agrees, the sheets' 0.6 and 0.3.
#[test]
fn multi_point_over_shadow_maps_honours_cut_outs_and_translucent_casters() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let sets = [("base", "shadow_map"), ("samples", "16")];
    let scene = cut_out_scene(area_light());
    check_area(&gpu, &scene, "multi_point", &sets, 1e-3, |p| through_checker(&scene, &corners(), p));
    check_area(&gpu, &sheets_scene(area_light()), "multi_point", &sets, 2e-3, |p| through_sheets(&corners(), p));
}

/// layered_attenuation: its layers pass through a cut-out's holes and its samples' depth images
/// alpha-test it, so the shadow is the checker's; translucent casters it leaves out (its
/// warning names them): S_l is 1 under the sheets.
#[test]
fn layered_attenuation_casts_cut_outs_and_leaves_translucent_casters_out() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let scene = cut_out_scene(area_light());
    check_area(&gpu, &scene, "layered_attenuation", &[("samples", "16")], 1e-3, |p| through_checker(&scene, &corners(), p));
    check_area(&gpu, &sheets_scene(area_light()), "layered_attenuation", &[("samples", "16")], 1e-3, |p| through_sheets(&corners(), p).map(|_| 1.0));
}


/// A textured translucent sheet (alpha rising along u and falling along v, magnified linearly,
/// repeated twice and mirrored by its transform): S_l is 1 − alpha where the ray crosses it, by
/// the CPU lookup (level 0, the magnification filter); PCF's kernel averages a few
/// millimetres of a ramp that changes by 0.2 over 30 cm.
#[test]
fn a_textured_translucent_sheet_lets_through_one_minus_its_alpha() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let image = Image::new("ramp", 4, 4, (0..16u32).flat_map(|i| [128, 128, 128, (40 + 50 * (i % 4) + 10 * (3 - i / 4)) as u8]).collect());
    let mut texture = TextureRef::new(0, Sampler { mag_filter: Filter::Linear, min_filter: Filter::Linear, mipmap_filter: None, wrap_s: Wrap::MirroredRepeat, wrap_t: Wrap::MirroredRepeat });
    texture.transform = glam::Affine2::from_scale(Vec2::splat(2.0));
    let tinted = Material { base_color_texture: Some(texture), ..glass("tinted glass", 0.9) };
    for light in [sun(), point()] {
        let scene = scene("textured glass", light.clone(), vec![tinted.clone()], vec![square("sheet", 1.0, 1.0, 1)], vec![image.clone()]);
        check_variants(&gpu, &scene, "1024", 0.01, |p| {
            let q = toward_light(&light, p, 1.0);
            let edge = inside(q, 1.0);
            let material = &scene.materials[1];
            let alpha = |uv: Vec2| material.alpha * material.base_color_texture.as_ref().map_or(1.0, |t| t.sample_alpha(&scene.images, uv));
            (on_ground(p) && edge.abs() > EDGE).then(|| if edge > 0.0 { 1.0 - alpha((Vec2::new(q.x, q.z) + 1.0) / 2.0) } else { 1.0 })
        });
    }
}

/// The panes the camera sees are shadowed too (the frame's translucent layers): the upper one
/// in full light, the lower one through the upper one alone (its own transmittance is not
/// between it and the light), the ground through both; so the composited radiance is
/// ray_traced's (exact hard shadows through the same panes) but at shadow edges.
#[test]
fn translucent_layers_are_lit_through_the_panes_in_front_of_them() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    for light in [sun(), point()] {
        let scene = sheets_scene(light.clone());
        let renderer = common::renderer(&gpu, &scene, FRAME);
        let exact = render_on(&renderer, "ray_traced", &[]);
        let mut variants: Vec<Sets> = vec![&[], &[("filter", "pcf")]];
        if matches!(light, LightKind::Point { .. }) {
            variants.push(&[("omni", "paraboloid")]);
        }
        // The pixels whose ground point and pane crossings lie away from every sheet's and
        // shadow's edge.
        let clear: Vec<bool> = exact.ws_position.iter().map(|p| p.is_some_and(|p| !near_an_edge(&light, p))).collect();
        let checked = clear.iter().filter(|&&c| c).count();
        assert!(checked > 5000, "{}: only {checked} pixels away from the edges", scene.name);
        for sets in variants {
            let images = render_on(&renderer, "shadow_map", &[sets, &[("size", "1024")]].concat());
            let off = (images.radiance.iter().zip(&exact.radiance).zip(&clear)).filter(|((l, e), c)| **c && (**l - **e).abs().max_element() > 1e-3 * e.max_element().max(0.1)).count();
            eprintln!("{} {sets:?}: radiance off on {off} of {checked} pixels", scene.name);
            assert_eq!(off, 0, "{} {sets:?}: radiance off ray_traced's on {off} of {checked} pixels", scene.name);
        }
    }
}

/// The camera's eye (`scene`'s camera).
const EYE: Vec3 = Vec3::new(1.5, 4.5, 2.5);

/// Whether the camera ray to ground point `p` crosses a pane within `EDGE` of its edge, or
/// the ground point or a crossing lies within `EDGE` of a pane's shadow's edge.
fn near_an_edge(light: &LightKind, p: Vec3) -> bool {
    let on_camera_ray = |y: f32| EYE + (p - EYE) * (EYE.y - y) / (EYE.y - p.y);
    let sheets = [(1.0, 1.0), (1.6, 0.5)];
    let points = [p, on_camera_ray(1.0), on_camera_ray(1.6)];
    let own_edges = sheets.iter().zip(&points[1..]).any(|(&(_, half), q)| inside(*q, half).abs() < EDGE);
    let shadow_edges = points.iter().any(|q| sheets.iter().filter(|(y, _)| *y > q.y + 1e-3).any(|&(y, half)| inside(toward_light(light, *q, y), half).abs() < EDGE));
    own_edges || shadow_edges
}
