//! Cut-out and translucent casters in the geometric techniques (shadow_volume, area_subdivision,
//! planar_projection, projective_texture), against closed forms computed on the CPU at each
//! pixel's G-buffer point: a ray toward the sun multiplies the transmittance of every quad it
//! crosses (1 − alpha for a translucent one, 0 or 1 for a cut-out by the CPU lookup at the
//! crossing, 0 for an opaque one), pixels whose ray passes within a margin of an edge or a
//! texel border left out.

mod common;

use common::{Frame, render_on};
use glam::{Vec2, Vec3};
use penumbra::FrameImages;
use penumbra_gpu::GpuContext;
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{AlphaMode, Camera, Filter, Image, Light, LightKind, Material, Mesh, Projection, Sampler, Scene, TextureRef, Wrap};

const FRAME: Frame = Frame::square(96, 1);

/// The way the sun's light travels.
fn sun() -> Vec3 {
    Vec3::new(0.3, -1.0, 0.2).normalize()
}

/// A parallelogram `center ± u ± v` facing u × v, uv (0, 0) at `center − u − v`, u along u.
#[derive(Clone, Copy)]
struct Quad {
    center: Vec3,
    u: Vec3,
    v: Vec3,
}

/// A horizontal quad at height `y`, facing up.
fn level(x: f32, y: f32, z: f32, half: f32) -> Quad {
    Quad { center: Vec3::new(x, y, z), u: Vec3::X * half, v: -Vec3::Z * half }
}

/// The six faces of a cube, facing out.
fn cube(center: Vec3, half: f32) -> Vec<Quad> {
    [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
        .into_iter()
        .map(|n| {
            let u = if n.x != 0.0 { Vec3::Z } else { Vec3::X } * half;
            Quad { center: center + n * half, u, v: n.cross(u) }
        })
        .collect()
}

impl Quad {
    /// Where the ray from `p` toward the sun crosses the quad (not at p itself): its uv and
    /// its distance from the quad's edges.
    fn crossing(&self, p: Vec3) -> Option<(Vec2, f32)> {
        let n = self.u.cross(self.v).normalize();
        let to_light = -sun();
        let s = n.dot(self.center - p) / n.dot(to_light);
        // Behind p, at p, or parallel to the ray (NaN).
        if s.is_nan() || s <= 1e-3 {
            return None;
        }
        let d = p + to_light * s - self.center;
        let (a, b) = (d.dot(self.u) / self.u.length_squared(), d.dot(self.v) / self.v.length_squared());
        let edge = ((1.0 - a.abs()) * self.u.length()).min((1.0 - b.abs()) * self.v.length());
        (edge > -0.5).then(|| (Vec2::new(0.5 * (a + 1.0), 0.5 * (b + 1.0)), edge))
    }
}

/// One caster (or receiver) of the test scenes: its quads and its material.
struct Part {
    name: &'static str,
    quads: Vec<Quad>,
    material: Material,
}

fn opaque(name: &'static str, quads: Vec<Quad>) -> Part {
    Part { name, quads, material: Material::diffuse(name, Vec3::splat(0.7)) }
}

fn translucent(name: &'static str, quads: Vec<Quad>, alpha: f32) -> Part {
    Part { name, quads, material: Material { alpha_mode: AlphaMode::Blend, alpha, double_sided: true, ..Material::diffuse(name, Vec3::ONE) } }
}

/// A part whose alpha comes from image `image` of the scene through `filter`.
fn textured(name: &'static str, quads: Vec<Quad>, mode: AlphaMode, image: usize, filter: Filter) -> Part {
    let sampler = Sampler { mag_filter: filter, min_filter: filter, mipmap_filter: None, wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::ClampToEdge };
    let material = Material { alpha_mode: mode, base_color_texture: Some(TextureRef::new(image, sampler)), double_sided: true, ..Material::diffuse(name, Vec3::ONE) };
    Part { name, quads, material }
}

fn mesh(part: &Part, material: usize) -> Mesh {
    let mut g = Geometry::default();
    let mut uvs = Vec::new();
    for q in &part.quads {
        let quad = shapes::quad(q.center, q.u, q.v);
        let base = g.ws_positions.len() as u32;
        g.triangles.extend(quad.triangles.iter().map(|t| t.map(|i| i + base)));
        uvs.extend(quad.ws_positions.iter().map(|&p| {
            let d = p - q.center;
            Vec2::new(0.5 * (d.dot(q.u) / q.u.length_squared() + 1.0), 0.5 * (d.dot(q.v) / q.v.length_squared() + 1.0))
        }));
        g.ws_positions.extend(quad.ws_positions);
        g.ws_normals.extend(quad.ws_normals);
    }
    let mut mesh = g.into_mesh(part.name, material);
    mesh.uvs = Some(uvs);
    mesh
}

/// A 6 × 6 m ground, `parts` over it, the sun, and a camera above looking down at an angle.
fn scene(parts: &[Part], images: Vec<Image>) -> Scene {
    let mut scene = Scene { name: "alpha shadows".into(), images, ..Default::default() };
    for (i, part) in [opaque("ground", vec![level(0.0, 0.0, 0.0, 3.0)])].iter().chain(parts).enumerate() {
        scene.materials.push(part.material.clone());
        scene.meshes.push(mesh(part, i));
    }
    scene.lights.push(Light { name: "sun".into(), kind: LightKind::Directional { ws_direction: sun(), irradiance: Vec3::splat(3.0) } });
    let projection = Projection::Perspective { yfov: 50f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(50.0) };
    scene.cameras.push(Camera::look_at("above", Vec3::new(0.3, 6.5, 3.0), Vec3::new(0.0, 0.0, 0.2), Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// S at `p` by the closed form, or `None` within `margin` (m) of an edge or a texel border.
fn expected(scene: &Scene, parts: &[Part], p: Vec3, margin: f32) -> Option<f32> {
    let mut s = 1.0;
    for part in parts {
        for quad in &part.quads {
            let Some((uv, edge)) = quad.crossing(p) else { continue };
            if edge.abs() < margin {
                return None;
            }
            if edge < 0.0 {
                continue;
            }
            let m = &part.material;
            let alpha_at = |uv: Vec2| m.alpha * m.base_color_texture.as_ref().map_or(1.0, |t| t.sample_alpha(&scene.images, uv));
            let alpha = alpha_at(uv);
            let du = margin / (2.0 * quad.u.length());
            let varies = [Vec2::X, -Vec2::X, Vec2::Y, -Vec2::Y].iter().any(|d| alpha_at(uv + *d * du) != alpha);
            if m.base_color_texture.is_some() && varies {
                return None;
            }
            s *= penumbra_scene::texture::transmittance(m.alpha_mode, alpha, m.alpha_cutoff);
        }
    }
    Some(s)
}

/// Compares S_l with the closed form on every pixel it decides; returns how many were compared
/// and the worst difference.
fn compare(scene: &Scene, parts: &[Part], images: &FrameImages, margin: f32, what: &str) -> (usize, f32) {
    let (mut compared, mut worst) = (0, 0.0f32);
    for (i, p) in images.ws_position.iter().enumerate() {
        let Some(p) = p else { continue };
        let Some(e) = expected(scene, parts, *p, margin) else { continue };
        let d = (images.visibility[0][i] - e).abs();
        if d > worst {
            worst = d;
            eprintln!("{what}: pixel {i} at {p}: S {} expected {e}", images.visibility[0][i]);
        }
        compared += 1;
    }
    (compared, worst)
}

/// The exact techniques and their variants, and projective_texture (whose light texels, about
/// 7 mm here, show within `PROJECTIVE_MARGIN` of an edge).
const EXACT: &[(&str, &[(&str, &str)])] = &[
    ("shadow_volume", &[("mode", "zpass")]),
    ("shadow_volume", &[("mode", "zfail")]),
    ("shadow_volume", &[("extract", "cpu")]),
    ("area_subdivision", &[]),
    ("planar_projection", &[]),
];
const PROJECTIVE: (&str, &[(&str, &str)]) = ("projective_texture", &[("size", "2048"), ("filter", "nearest")]);
const PROJECTIVE_MARGIN: f32 = 0.02;

/// The exact techniques' margin: well under a pixel (6 cm on the ground), and twice the
/// tolerance of a linear cut-out's contour (1/64 of a 10 cm texel).
const EXACT_MARGIN: f32 = 4e-3;

/// Every technique of `exact` within 1e-5 of the closed form (margin EXACT_MARGIN),
/// projective_texture within it too but with its margin; each compares at least `min_pixels`.
fn check_all(parts: &[Part], images: Vec<Image>, min_pixels: usize, exact: &[(&str, &[(&str, &str)])]) {
    let gpu = GpuContext::new().unwrap();
    let scene = scene(parts, images);
    let renderer = common::renderer(&gpu, &scene, FRAME);
    for &(technique, sets) in exact.iter().chain([&PROJECTIVE]) {
        let margin = if technique == PROJECTIVE.0 { PROJECTIVE_MARGIN } else { EXACT_MARGIN };
        let images = render_on(&renderer, technique, sets);
        let what = format!("{technique} {sets:?}");
        let (compared, worst) = compare(&scene, parts, &images, margin, &what);
        eprintln!("{what}: {compared} pixels, worst |ΔS| {worst:.2e}");
        assert!(compared >= min_pixels, "{what}: only {compared} pixels compared");
        assert!(worst <= 1e-5, "{what}: S off the closed form by {worst}");
    }
}

#[test]
fn translucent_sheets_multiply_and_a_receiver_above_them_stays_lit() {
    let parts = [
        translucent("pane 0.4", vec![level(-1.2, 1.2, 0.0, 0.7)], 0.4),
        translucent("pane 0.7", vec![level(-0.7, 1.6, 0.3, 0.6)], 0.7),
        // Crossed twice by every ray through it: (1 − 0.5)².
        translucent("glass cube", cube(Vec3::new(1.3, 0.8, -0.6), 0.4), 0.5),
        // In front of both panes as the sun sees it (above them): lit on top, its shadow 0.
        opaque("plate over the panes", vec![level(-1.0, 2.0, -0.2, 0.35)]),
    ];
    check_all(&parts, Vec::new(), 3000, EXACT);
}

/// A 4 × 4 checker of solid and empty texels.
fn checker() -> Image {
    Image::new("checker", 4, 4, (0..16).flat_map(|i| [90, 90, 90, if (i % 4 + i / 4) % 2 == 0 { 255 } else { 0 }]).collect())
}

/// A 16 × 16 disc of radius 5 texels whose alpha falls off linearly, for linear filtering.
fn disc() -> Image {
    let alpha = |x: u32, y: u32| (255.0 * (1.0 - Vec2::new(x as f32 + 0.5, y as f32 + 0.5).distance(Vec2::splat(8.0)) / 10.0).clamp(0.0, 1.0)) as u8;
    Image::new("disc", 16, 16, (0..256).flat_map(|i| [90, 90, 90, alpha(i % 16, i / 16)]).collect())
}

#[test]
fn cut_outs_cast_their_texels_and_receive_on_their_solid_ones() {
    let parts = [
        textured("checker", vec![level(-0.9, 1.0, 0.2, 1.0)], AlphaMode::Mask, 0, Filter::Nearest),
        // Under linear filtering the polygons follow the bilinear contour to 1/64 texel (1.6 mm
        // on this 1.6 m sheet), within the margin.
        textured("disc", vec![level(1.4, 0.9, -0.5, 0.8)], AlphaMode::Mask, 1, Filter::Linear),
        // Over the checker: the checker's solid texels receive its shadow.
        opaque("plate over the checker", vec![level(-1.1, 2.0, 0.0, 0.3)]),
    ];
    check_all(&parts, vec![checker(), disc()], 3000, EXACT);
}

/// A 2 × 2 texture of alphas 0.2, 0.5, 0.8 and 1.
fn alphas() -> Image {
    Image::new("alphas", 2, 2, [51u8, 128, 204, 255].iter().flat_map(|&a| [200, 200, 200, a]).collect())
}

#[test]
fn a_textured_translucent_sheet_is_followed_texel_by_texel_where_the_texture_is_read() {
    // planar_projection and projective_texture read the texture per fragment: 1 − alpha texel
    // by texel. (shadow_volume and area_subdivision cast the mean instead, with a warning:
    // `the_volume_techniques_cast_a_textured_translucent_sheet_s_mean`.)
    let parts = [textured("stained glass", vec![level(0.0, 1.2, 0.0, 1.0)], AlphaMode::Blend, 0, Filter::Nearest)];
    check_all(&parts, vec![alphas()], 3000, &[("planar_projection", &[])]);
}

#[test]
fn the_volume_techniques_cast_a_textured_translucent_sheet_s_mean() {
    let gpu = GpuContext::new().unwrap();
    let parts = [textured("stained glass", vec![level(0.0, 1.2, 0.0, 1.0)], AlphaMode::Blend, 0, Filter::Nearest)];
    let scene = scene(&parts, vec![alphas()]);
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let mean = 1.0 - (51.0 + 128.0 + 204.0 + 255.0) / (4.0 * 255.0);
    for technique in ["shadow_volume", "area_subdivision"] {
        let images = render_on(&renderer, technique, &[]);
        let mut under = 0;
        for (i, p) in images.ws_position.iter().enumerate() {
            let Some(p) = p else { continue };
            let Some((_, edge)) = parts[0].quads[0].crossing(*p) else { continue };
            if edge > 1e-3 {
                assert!((images.visibility[0][i] - mean).abs() < 1e-5, "{technique}: S {} under the sheet, its mean transmittance is {mean}", images.visibility[0][i]);
                under += 1;
            }
        }
        assert!(under > 500, "{technique}: {under} pixels under the sheet");
    }
}
