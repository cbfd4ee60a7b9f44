//! Shadows through cut-outs and translucent casters against closed forms: horizontal sheets
//! over a ground under a sun straight down, so that a ground point's S_l is the product of the
//! transmittances of the sheets above it, at the point straight above it. Each technique that
//! honours the material is checked per pixel at the G-buffer's own points, away from the
//! sheets' and texels' edges (by `MARGIN`), against that product computed on the CPU.

mod common;

use common::Frame;
use glam::{Quat, Vec2, Vec3};
use penumbra_gpu::GpuContext;
use penumbra_scene::shapes;
use penumbra_scene::{AlphaMode, Camera, Filter, Image, Light, LightKind, Material, Projection, Sampler, Scene, TextureRef, Wrap};

const SIZE: u32 = 128;
/// Metres from a sheet's edge or a texel's border within which pixels are not checked: the
/// rasterizer's and the tracer's edges may round to either side.
const MARGIN: f32 = 0.03;

/// The techniques whose shadows through these sheets are exact, with their parameters, and
/// the largest |ΔS| each may show at a checked pixel.
const EXACT: &[(&str, &[(&str, &str)], f32)] = &[("reference", &[], 1e-5), ("ray_traced", &[], 1e-5)];

/// A horizontal sheet: centre, half-extents in x and z, its material (in `Scene::materials`).
struct Sheet {
    centre: Vec3,
    half: Vec2,
    material: usize,
}

impl Sheet {
    /// Its texture coordinates at a point of its plane: u along +x, v along +z, 0 to 1.
    fn uv(&self, p: Vec3) -> Vec2 {
        Vec2::new((p.x - self.centre.x + self.half.x) / (2.0 * self.half.x), (p.z - self.centre.z + self.half.y) / (2.0 * self.half.y))
    }

    fn mesh(&self, name: &str) -> penumbra_scene::Mesh {
        let mut mesh = shapes::quad(self.centre, Vec3::X * self.half.x, Vec3::Z * -self.half.y).into_mesh(name, self.material);
        mesh.uvs = Some(mesh.ws_positions.iter().map(|&p| self.uv(p)).collect());
        mesh
    }
}

/// A sun straight down and a camera looking at the ground from the side and above.
fn finish(mut scene: Scene) -> Scene {
    scene.lights.push(Light { name: "sun".into(), kind: LightKind::Directional { ws_direction: -Vec3::Y, irradiance: Vec3::splat(3.0) } });
    let projection = Projection::Perspective { yfov: 50f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(40.0) };
    scene.cameras.push(Camera::look_at("main", Vec3::new(1.0, 5.0, 4.5), Vec3::new(0.0, 0.0, 0.0), Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// A ground, `sheets` above it, and (when `boxed`) an opaque box standing above the sheets:
/// the box's top must stay lit, its shadow dark.
fn sheets_scene(name: &str, images: Vec<Image>, materials: Vec<Material>, sheets: &[Sheet]) -> Scene {
    let mut scene = Scene { name: name.into(), images, materials, ..Default::default() };
    let ground = scene.materials.len();
    scene.materials.push(Material::diffuse("ground", Vec3::splat(0.8)));
    scene.meshes.push(shapes::plane(Vec3::ZERO, Vec3::Y, 4.0).into_mesh("ground", ground));
    for (i, sheet) in sheets.iter().enumerate() {
        scene.meshes.push(sheet.mesh(&format!("sheet {i}")));
    }
    finish(scene)
}

/// The footprint in x and z of the opaque box `uniform_translucent_sheets…` stands above the
/// sheets (none elsewhere): 0 under it.
const BOX: (Vec2, Vec2) = (Vec2::new(-0.2, -0.2), Vec2::new(0.2, 0.2));

/// The closed form: the product over the sheets above `p` of their transmittance there (the
/// CPU lookup of penumbra_scene::texture), 0 under an opaque box in `boxes`, or None within
/// `MARGIN` of an edge or border.
fn expected(scene: &Scene, sheets: &[Sheet], boxes: &[(Vec2, Vec2)], p: Vec3, cells: f32) -> Option<f32> {
    for (lo, hi) in boxes {
        let xz = Vec2::new(p.x, p.z);
        let inside = (xz - *lo).min(*hi - xz).min_element();
        if inside.abs() < MARGIN {
            return None;
        }
        if inside > 0.0 {
            return Some(0.0);
        }
    }
    let mut s = 1.0;
    for sheet in sheets.iter().filter(|s| s.centre.y > p.y + 1e-3) {
        let above = Vec3::new(p.x, sheet.centre.y, p.z);
        let uv = sheet.uv(above);
        let metres = uv * 2.0 * sheet.half;
        let edge = metres.min(2.0 * sheet.half - metres).min_element();
        if edge.abs() < MARGIN {
            return None;
        }
        if edge < 0.0 {
            continue;
        }
        let cell = uv * cells;
        if ((cell - cell.round()).abs() * 2.0 * sheet.half / cells).min_element() < MARGIN && cells > 1.0 {
            return None;
        }
        let material = &scene.materials[sheet.material];
        let alpha = material.alpha * material.base_color_texture.as_ref().map_or(1.0, |t| t.sample_alpha(&scene.images, uv));
        s *= penumbra_scene::texture::transmittance(material.alpha_mode, alpha, material.alpha_cutoff);
    }
    Some(s)
}

/// Renders every exact technique and checks each ground pixel against the closed form.
fn check(scene: &Scene, sheets: &[Sheet], boxes: &[(Vec2, Vec2)], cells: f32) {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let renderer = common::renderer(&gpu, scene, Frame::square(SIZE, 0));
    for (technique, params, tolerance) in EXACT {
        let images = common::render_on(&renderer, technique, params);
        let (mut checked, mut shaded) = (0, 0);
        for (p, s) in images.ws_position.iter().zip(&images.visibility[0]) {
            let Some(p) = p.filter(|p| p.y.abs() < 1e-4) else { continue };
            let Some(expected) = expected(scene, sheets, boxes, p, cells) else { continue };
            assert!((s - expected).abs() <= *tolerance, "{}, {technique}: S = {s} at {p}, expected {expected}", scene.name);
            checked += 1;
            shaded += (expected < 1.0) as usize;
        }
        assert!(checked > 3000 && shaded > 300, "{}, {technique}: {checked} pixels checked, {shaded} of them shadowed", scene.name);
    }
}

fn blend(name: &str, alpha: f32) -> Material {
    Material { alpha_mode: AlphaMode::Blend, alpha, double_sided: true, ..Material::diffuse(name, Vec3::ONE) }
}

#[test]
fn uniform_translucent_sheets_multiply_and_leave_what_is_above_them_lit() {
    let sheets = [
        Sheet { centre: Vec3::new(-0.5, 1.0, 0.0), half: Vec2::new(1.0, 1.0), material: 0 },
        Sheet { centre: Vec3::new(0.5, 1.6, 0.3), half: Vec2::new(1.0, 0.8), material: 1 },
    ];
    let mut scene = sheets_scene("two panes", Vec::new(), vec![blend("pane 0.4", 0.4), blend("pane 0.3", 0.3)], &sheets);
    // A box standing over both sheets: its top is in front of them, seen from the sun.
    let material = scene.materials.len();
    scene.materials.push(Material::diffuse("box", Vec3::splat(0.5)));
    let (centre, half) = ((BOX.0 + BOX.1) / 2.0, (BOX.1 - BOX.0) / 2.0);
    let geometry = shapes::cuboid(Vec3::new(centre.x, 2.2, centre.y), Vec3::new(half.x, 0.1, half.y), Quat::IDENTITY);
    scene.meshes.push(geometry.into_mesh("box", material));
    let scene = penumbra_scene::validate::validate(scene).unwrap();
    check(&scene, &sheets, &[BOX], 1.0);
    // The box's top (y = 2.3) is lit by every exact technique.
    let gpu = GpuContext::new().unwrap();
    let renderer = common::renderer(&gpu, &scene, Frame::square(SIZE, 0));
    for (technique, params, _) in EXACT {
        let images = common::render_on(&renderer, technique, params);
        let top: Vec<f32> = (images.ws_position.iter().zip(&images.visibility[0])).filter(|(p, _)| p.is_some_and(|p| (p.y - 2.3).abs() < 1e-4)).map(|(_, s)| *s).collect();
        assert!(top.len() > 20 && top.iter().all(|&s| s == 1.0), "{technique}: the box's top is darkened by the panes below it: {top:?}");
    }
}

/// A `cells` × `cells` image of alpha `alpha(x, y)`, grey.
fn alpha_image(cells: u32, alpha: impl Fn(u32, u32) -> u8) -> Image {
    Image::new("alpha", cells, cells, (0..cells * cells).flat_map(|i| [128, 128, 128, alpha(i % cells, i / cells)]).collect())
}

fn sampler(filter: Filter, wrap: Wrap) -> Sampler {
    Sampler { mag_filter: filter, min_filter: filter, mipmap_filter: None, wrap_s: wrap, wrap_t: wrap }
}

#[test]
fn a_cut_out_checker_casts_its_texels() {
    let image = alpha_image(4, |x, y| if (x + y) % 2 == 0 { 255 } else { 0 });
    let texture = TextureRef::new(0, sampler(Filter::Nearest, Wrap::ClampToEdge));
    let cutout = Material { alpha_mode: AlphaMode::Mask, double_sided: true, base_color_texture: Some(texture), ..Material::diffuse("checker", Vec3::ONE) };
    let sheets = [Sheet { centre: Vec3::new(0.0, 1.0, 0.0), half: Vec2::new(1.2, 1.2), material: 0 }];
    check(&sheets_scene("checker", vec![image], vec![cutout], &sheets), &sheets, &[], 4.0);
}

#[test]
fn a_textured_translucent_sheet_lets_through_one_minus_its_bilinear_alpha() {
    // Alpha rising along u and falling along v, magnified linearly; repeated twice over the
    // sheet by the transform, mirrored.
    let image = alpha_image(4, |x, y| (40 + 50 * x + 10 * (3 - y)) as u8);
    let mut texture = TextureRef::new(0, sampler(Filter::Linear, Wrap::MirroredRepeat));
    texture.transform = glam::Affine2::from_scale(Vec2::splat(2.0));
    let glass = Material { base_color_texture: Some(texture), ..blend("tinted glass", 0.9) };
    let sheets = [Sheet { centre: Vec3::new(0.0, 1.0, 0.0), half: Vec2::new(1.2, 1.2), material: 0 }];
    check(&sheets_scene("textured glass", vec![image], vec![glass], &sheets), &sheets, &[], 1.0);
}
