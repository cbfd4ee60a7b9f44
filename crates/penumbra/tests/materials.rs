//! The G-buffer honours materials: a texture's colour multiplies the base colour (decoded from
//! sRGB), a cut-out's holes show what lies behind them texel for texel, and translucent or
//! invisible surfaces are not the first surface of any pixel (the comparison's points stay
//! the first opaque surface). Each is checked against the CPU lookup of penumbra_scene::texture
//! at the G-buffer's own points.

mod common;

use common::Frame;
use glam::{Vec2, Vec3};
use penumbra_gpu::GpuContext;
use penumbra_scene::shapes;
use penumbra_scene::{AlphaMode, Camera, Filter, Image, Light, LightKind, Material, Projection, Sampler, Scene, TextureRef, Wrap};

const SIZE: u32 = 96;

fn nearest_clamped() -> Sampler {
    Sampler { mag_filter: Filter::Nearest, min_filter: Filter::Nearest, mipmap_filter: None, wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::ClampToEdge }
}

/// A horizontal square of half-size `half` at height `y`, facing up, with texture coordinates
/// (x + half, z + half) / 2 half: u along +x, v along +z.
fn square(name: &str, y: f32, half: f32, material: usize) -> penumbra_scene::Mesh {
    let mut mesh = shapes::plane(Vec3::new(0.0, y, 0.0), Vec3::Y, half).into_mesh(name, material);
    mesh.uvs = Some(mesh.ws_positions.iter().map(|p| planar_uv(*p, half)).collect());
    mesh
}

fn planar_uv(p: Vec3, half: f32) -> Vec2 {
    Vec2::new((p.x + half) / (2.0 * half), (p.z + half) / (2.0 * half))
}

/// A sun straight down with irradiance π, so a surface of albedo ρ has radiance ρ, and a
/// camera 4 m above the origin looking down.
fn lit_from_above(mut scene: Scene) -> Scene {
    scene.lights.push(Light { name: "sun".into(), kind: LightKind::Directional { ws_direction: -Vec3::Y, irradiance: Vec3::splat(std::f32::consts::PI) } });
    let projection = Projection::Perspective { yfov: 40f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(20.0) };
    scene.cameras.push(Camera::look_at("above", Vec3::new(0.0, 4.0, 0.0), Vec3::ZERO, Vec3::NEG_Z, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// sRGB codes of a 2 × 2 texture, row-major from the top-left (u, v) = (0, 0).
const TEXELS: [[u8; 3]; 4] = [[255, 0, 0], [0, 128, 0], [0, 0, 64], [200, 200, 200]];

#[test]
fn a_texture_multiplies_the_base_colour_in_linear_light() {
    let mut scene = Scene { name: "textured ground".into(), ..Default::default() };
    scene.images.push(Image::new("quadrants", 2, 2, TEXELS.iter().flat_map(|t| [t[0], t[1], t[2], 255]).collect()));
    let base_color = Vec3::new(0.5, 1.0, 0.8);
    scene.materials.push(Material { base_color_texture: Some(TextureRef::new(0, nearest_clamped())), ..Material::diffuse("ground", base_color) });
    scene.meshes.push(square("ground", 0.0, 1.0, 0));
    let scene = lit_from_above(scene);
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let images = common::render(&gpu, &scene, Frame::square(SIZE, 0), "none", &[]);
    let lut = penumbra_scene::texture::srgb_to_linear_table();
    let mut checked = 0;
    for (p, radiance) in images.ws_position.iter().zip(&images.radiance) {
        let Some(p) = p else { continue };
        let uv = planar_uv(*p, 1.0);
        // Away from the texel borders, where the raster's coordinates may round either way.
        if (uv - Vec2::splat(0.5)).abs().min_element() < 0.02 || uv.min_element() < 0.0 || uv.max_element() > 1.0 {
            continue;
        }
        let texel = TEXELS[(2 * (uv.y >= 0.5) as usize) + (uv.x >= 0.5) as usize];
        let expected = base_color * Vec3::new(lut[texel[0] as usize], lut[texel[1] as usize], lut[texel[2] as usize]);
        assert!((*radiance - expected).abs().max_element() < 2e-3, "at uv {uv}: radiance {radiance}, expected {expected}");
        checked += 1;
    }
    assert!(checked > SIZE * SIZE / 4, "only {checked} pixels checked");
}

/// A 4 × 4 checker of alpha 0 and 255 (nearest): a cut-out grid.
fn checker() -> Image {
    let texels = (0..16).flat_map(|i| {
        let solid = (i % 4 + i / 4) % 2 == 0;
        [90, 90, 90, if solid { 255 } else { 0 }]
    });
    Image::new("checker", 4, 4, texels.collect())
}

/// A ground at y = 0 and a 2 × 2 m sheet of `sheet` 1 m above it.
fn sheet_over_ground(sheet: Material) -> Scene {
    let mut scene = Scene { name: "sheet over ground".into(), ..Default::default() };
    scene.images.push(checker());
    scene.materials.push(Material::diffuse("ground", Vec3::splat(0.8)));
    scene.materials.push(sheet);
    scene.meshes.push(square("ground", 0.0, 3.0, 0));
    scene.meshes.push(square("sheet", 1.0, 1.0, 1));
    lit_from_above(scene)
}

#[test]
fn a_cut_out_shows_the_ground_through_its_holes_texel_for_texel() {
    let texture = TextureRef::new(0, nearest_clamped());
    let sheet = Material { alpha_mode: AlphaMode::Mask, double_sided: true, base_color_texture: Some(texture.clone()), ..Material::diffuse("cut-out", Vec3::ONE) };
    let scene = sheet_over_ground(sheet);
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let images = common::render(&gpu, &scene, Frame::square(SIZE, 0), "none", &[]);
    let eye = Vec3::new(0.0, 4.0, 0.0);
    let (mut on_sheet, mut through) = (0, 0);
    for p in images.ws_position.iter().flatten() {
        // Where the camera ray to this point crosses the sheet's plane, and the sheet's alpha there.
        let crossing = eye + (*p - eye) * ((eye.y - 1.0) / (eye.y - p.y));
        let uv = planar_uv(crossing, 1.0);
        let near_a_border = ((uv * 4.0) - (uv * 4.0).round()).abs().min_element() < 0.02;
        if near_a_border || uv.min_element() < 0.0 || uv.max_element() > 1.0 {
            continue;
        }
        let solid = texture.sample_alpha(&scene.images, uv) >= 0.5;
        if solid {
            assert!((p.y - 1.0).abs() < 1e-4, "uv {uv} is solid on the sheet but the pixel sees {p}");
            on_sheet += 1;
        } else {
            assert!(p.y.abs() < 1e-4, "uv {uv} is a hole but the pixel sees {p}");
            through += 1;
        }
    }
    assert!(on_sheet > 500 && through > 500, "{on_sheet} pixels on the sheet, {through} through its holes");
}

#[test]
fn translucent_and_invisible_surfaces_are_no_pixel_s_first_surface() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let translucent = Material { alpha_mode: AlphaMode::Blend, alpha: 0.4, double_sided: true, ..Material::diffuse("glass", Vec3::ONE) };
    let invisible = Material { alpha_mode: AlphaMode::Mask, alpha: 0.2, ..Material::diffuse("below its cutoff", Vec3::ONE) };
    for sheet in [translucent, invisible] {
        let name = sheet.name.clone();
        let scene = sheet_over_ground(sheet);
        let images = common::render(&gpu, &scene, Frame::square(SIZE, 0), "none", &[]);
        let seen: Vec<Vec3> = images.ws_position.iter().flatten().copied().collect();
        assert_eq!(seen.len(), (SIZE * SIZE) as usize, "{name}: the ground fills the frame");
        assert!(seen.iter().all(|p| p.y.abs() < 1e-4), "{name}: a pixel sees the sheet");
    }
}

/// Two translucent sheets of alphas `alphas` (albedos `albedos`) over the ground, 1 m and
/// 1.5 m up, overlapping where x ∈ (-0.2, 0.2): the camera looks down through them.
fn two_sheets(alphas: [f32; 2], albedos: [f32; 2]) -> Scene {
    let mut scene = Scene { name: "two sheets".into(), ..Default::default() };
    scene.materials.push(Material::diffuse("ground", Vec3::splat(0.8)));
    for (a, rho) in alphas.iter().zip(albedos) {
        scene.materials.push(Material { alpha_mode: AlphaMode::Blend, alpha: *a, double_sided: true, ..Material::diffuse("glass", Vec3::splat(rho)) });
    }
    scene.meshes.push(square("ground", 0.0, 3.0, 0));
    let mut left = square("left sheet", 1.0, 0.6, 1);
    left.ws_positions.iter_mut().for_each(|p| p.x -= 0.4);
    let mut right = square("right sheet", 1.5, 0.6, 2);
    right.ws_positions.iter_mut().for_each(|p| p.x += 0.4);
    scene.meshes.extend([left, right]);
    lit_from_above(scene)
}

#[test]
fn translucent_layers_are_composited_front_to_back_over_the_opaque_frame() {
    // Under a sun of irradiance π every lit Lambertian surface has radiance ρ · S.
    let (alphas, albedos, ground) = ([0.4f32, 0.3], [0.9f32, 0.2], 0.8f32);
    let scene = two_sheets(alphas, albedos);
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let renderer = common::renderer(&gpu, &scene, Frame::square(SIZE, 0));
    // With `none` nothing is shadowed; ray_traced and the reference shadow the ground under
    // each sheet by 1 − α (and the lower sheet under the upper one).
    for (technique, shadowed) in [("none", false), ("ray_traced", true), ("reference", true)] {
        let images = common::render_on(&renderer, technique, &[]);
        let eye = Vec3::new(0.0, 4.0, 0.0);
        let mut checked = [0; 3];
        for (p, radiance) in images.ws_position.iter().zip(&images.radiance) {
            let Some(p) = p else { continue };
            assert!(p.y.abs() < 1e-4, "{technique}: the first opaque surface is the ground, not {p}");
            // Where the camera ray to this ground point crosses each sheet's plane.
            let at = |y: f32| eye + (*p - eye) * ((eye.y - y) / (eye.y - p.y));
            let over = |q: Vec3, centre_x: f32| (q.x - centre_x).abs() < 0.57 && q.z.abs() < 0.57;
            let outside = |q: Vec3, centre_x: f32| (q.x - centre_x).abs() > 0.63 || q.z.abs() > 0.63;
            let (left, right) = (at(1.0), at(1.5));
            let (in_left, in_right) = (over(left, -0.4), over(right, 0.4));
            if !(in_left || outside(left, -0.4)) || !(in_right || outside(right, 0.4)) {
                continue;
            }
            // Sun shadows fall straight down: the ground point is under a sheet where its x, z are.
            let transmitted = |x_centre: f32, a: f32| if shadowed && (p.x - x_centre).abs() < 0.6 && p.z.abs() < 0.6 { 1.0 - a } else { 1.0 };
            if ((p.x + 0.4).abs() - 0.6).abs() < 0.03 || ((p.x - 0.4).abs() - 0.6).abs() < 0.03 || (p.z.abs() - 0.6).abs() < 0.03 {
                continue;
            }
            let ground_l = ground * transmitted(-0.4, alphas[0]) * transmitted(0.4, alphas[1]);
            // The lower (left) sheet lies under the upper (right) one where they overlap.
            let left_l = albedos[0] * if shadowed && (left.x - 0.4).abs() < 0.6 { 1.0 - alphas[1] } else { 1.0 };
            let right_l = albedos[1];
            let mut expected = ground_l;
            if in_left {
                expected = alphas[0] * left_l + (1.0 - alphas[0]) * expected;
            }
            if in_right {
                expected = alphas[1] * right_l + (1.0 - alphas[1]) * expected;
            }
            assert!((radiance.x - expected).abs() < 2e-3, "{technique} at {p} (through left {in_left}, right {in_right}): {} expected {expected}", radiance.x);
            checked[in_left as usize + in_right as usize] += 1;
        }
        assert!(checked.iter().all(|&n| n > 100), "{technique}: pixels through 0, 1 and 2 sheets: {checked:?}");
    }
}
