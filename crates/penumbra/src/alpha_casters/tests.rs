//! The cut-outs' polygons against the CPU lookup every shadow ray makes: points inside the
//! polygons are the points the lookup calls solid (nearest: exactly, away from texel borders;
//! linear: away from a band of twice ARC_TOLERANCE around the contour), and areas in closed form.

use super::solid::{Exceeded, SolidMesh, solid_mesh};
use super::texel_grid::ARC_TOLERANCE;
use super::{Abilities, Cast, cut_out, mesh_casts};
use glam::{Affine2, Vec2, Vec3};
use penumbra_scene::{AlphaMode, Filter, Image, Material, Mesh, Sampler, Scene, TextureRef, Wrap, shapes};

fn sampler(filter: Filter, wrap: Wrap) -> Sampler {
    Sampler { mag_filter: filter, min_filter: filter, mipmap_filter: None, wrap_s: wrap, wrap_t: wrap }
}

/// A `n` × `n` image whose alpha is `alpha(x, y)` (0..=255) at texel (x, y).
fn image(n: u32, alpha: impl Fn(u32, u32) -> u8) -> Image {
    Image::new("alpha", n, n, (0..n * n).flat_map(|i| [200, 200, 200, alpha(i % n, i / n)]).collect())
}

/// The unit square [0, 1]² in the xz plane at y = 0, with uv = (x, z) · `repeat` (two triangles),
/// cut out by `image` through `sampler` and `transform`.
fn square_scene(image: Image, sampler: Sampler, repeat: f32, transform: Affine2) -> Scene {
    let mut mesh: Mesh = shapes::quad(Vec3::new(0.5, 0.0, 0.5), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, -0.5)).into_mesh("sheet", 0);
    mesh.uvs = Some(mesh.ws_positions.iter().map(|p| Vec2::new(p.x, p.z) * repeat).collect());
    let texture = TextureRef { transform, ..TextureRef::new(0, sampler) };
    let material = Material { alpha_mode: AlphaMode::Mask, base_color_texture: Some(texture), ..Material::diffuse("cut-out", Vec3::ONE) };
    Scene { name: "cut-out".into(), meshes: vec![mesh], materials: vec![material], images: vec![image], ..Default::default() }
}

/// The world area of the solid mesh's triangles.
fn area(solid: &SolidMesh) -> f64 {
    let p = |i: u32| solid.ws_positions[i as usize].as_dvec3();
    solid.triangles.iter().map(|t| 0.5 * (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).length()).sum()
}

/// Whether the square's point (x, z) lies in one of the solid triangles.
fn inside(solid: &SolidMesh, x: f64, z: f64) -> bool {
    let q = glam::DVec2::new(x, z);
    solid.triangles.iter().any(|t| {
        let [a, b, c] = t.map(|i| {
            let p = solid.ws_positions[i as usize].as_dvec3();
            glam::DVec2::new(p.x, p.z)
        });
        let s = [(b - a).perp_dot(q - a), (c - b).perp_dot(q - b), (a - c).perp_dot(q - c)];
        s.iter().all(|&v| v >= -1e-12) || s.iter().all(|&v| v <= 1e-12)
    })
}

/// Solid by the CPU lookup at the square's point (x, z): what a shadow ray sees.
fn solid_at(scene: &Scene, x: f32, z: f32) -> bool {
    let material = &scene.materials[0];
    let uv = Vec2::new(x, z) * repeat_of(scene);
    material.alpha * material.base_color_texture.as_ref().unwrap().sample_alpha(&scene.images, uv) >= material.alpha_cutoff
}

fn repeat_of(scene: &Scene) -> f32 {
    let mesh = &scene.meshes[0];
    let (p, uv) = (mesh.ws_positions[2], mesh.uvs.as_ref().unwrap()[2]);
    if p.x != 0.0 { uv.x / p.x } else { uv.y / p.z }
}

/// Compares the polygons with the lookup on an n × n grid of points (jittered off the grid's
/// symmetry), skipping points within `margin` (world units) of where the lookup changes;
/// returns how many points were compared.
fn agrees_with_the_lookup(scene: &Scene, solid: &SolidMesh, n: usize, margin: f32) -> usize {
    let mut compared = 0;
    for j in 0..n {
        for i in 0..n {
            let (x, z) = ((i as f32 + 0.37) / n as f32, (j as f32 + 0.61) / n as f32);
            let here = solid_at(scene, x, z);
            let near = [(margin, 0.0), (-margin, 0.0), (0.0, margin), (0.0, -margin)].iter().any(|(dx, dz)| solid_at(scene, x + dx, z + dz) != here);
            if near {
                continue;
            }
            assert_eq!(inside(solid, x as f64, z as f64), here, "at ({x}, {z}): the polygons and the lookup disagree");
            compared += 1;
        }
    }
    compared
}

fn checker(n: u32) -> Image {
    image(n, |x, y| if (x + y) % 2 == 0 { 255 } else { 0 })
}

#[test]
fn a_nearest_checker_cuts_exactly_its_solid_texels() {
    let scene = square_scene(checker(8), sampler(Filter::Nearest, Wrap::Repeat), 1.0, Affine2::IDENTITY);
    let solid = solid_mesh(&scene, 0, 1 << 20).unwrap();
    assert!((area(&solid) - 0.5).abs() < 1e-6, "area {}", area(&solid));
    let compared = agrees_with_the_lookup(&scene, &solid, 200, 1e-3);
    assert!(compared > 35_000, "{compared}");
    // Two triangles, both crossed by texel borders.
    assert_eq!((solid.stats.cut, solid.stats.whole, solid.stats.empty), (2, 0, 0));
}

#[test]
fn wraps_repeat_clamp_and_mirror_as_the_lookup_does() {
    // A 4 × 4 image solid in its left column and top row only: wrapped, clamped and mirrored
    // over uv in [0, 2.5]², the three modes give different patterns.
    let l_shape = || image(4, |x, y| if x == 0 || y == 0 { 255 } else { 0 });
    for wrap in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
        let scene = square_scene(l_shape(), sampler(Filter::Nearest, wrap), 2.5, Affine2::IDENTITY);
        let solid = solid_mesh(&scene, 0, 1 << 20).unwrap();
        let compared = agrees_with_the_lookup(&scene, &solid, 160, 1e-3);
        assert!(compared > 20_000, "{wrap:?}: {compared}");
        // Solid where u or v falls in the solid column or row: over [0, 2.5] a band of 0.75
        // of each axis when wrapped (at 0, 1 and 2) or mirrored (at 0, 1.75 and 2), of 0.25
        // when clamped (past 1 the lookup reads the last column, solid in row 0 only); the
        // union's area in uv², over the square's 2.5² of uv.
        let band = if wrap == Wrap::ClampToEdge { 0.25 } else { 0.75 };
        let expected = (2.0 * band * 2.5 - band * band) / 6.25;
        assert!((area(&solid) - expected).abs() < 1e-6, "{wrap:?}: area {}, expected {expected}", area(&solid));
    }
}

#[test]
fn the_texture_transform_moves_the_pattern() {
    let transform = Affine2::from_scale_angle_translation(Vec2::new(1.5, 0.75), 0.3, Vec2::new(0.1, -0.2));
    let scene = square_scene(checker(4), sampler(Filter::Nearest, Wrap::MirroredRepeat), 1.0, transform);
    let solid = solid_mesh(&scene, 0, 1 << 20).unwrap();
    let compared = agrees_with_the_lookup(&scene, &solid, 160, 2e-3);
    assert!(compared > 20_000, "{compared}");
}

/// A circle of radius `r` texels (alpha falling linearly from 255 at the centre to 0 at 2r),
/// its cutoff at the half level.
fn circle(n: u32, r: f32) -> Image {
    image(n, |x, y| {
        let d = Vec2::new(x as f32 + 0.5, y as f32 + 0.5).distance(Vec2::splat(n as f32 / 2.0));
        (255.0 * (1.0 - d / (2.0 * r)).clamp(0.0, 1.0)).round() as u8
    })
}

#[test]
fn a_linear_circle_follows_the_bilinear_contour_to_its_tolerance() {
    let n = 16;
    let scene = square_scene(circle(n, 5.0), sampler(Filter::Linear, Wrap::ClampToEdge), 1.0, Affine2::IDENTITY);
    let solid = solid_mesh(&scene, 0, 1 << 20).unwrap();
    // Within twice the tolerance of the contour (in world units: a texel is 1/n), every point
    // agrees with the lookup.
    let margin = 2.0 * ARC_TOLERANCE as f32 / n as f32;
    let compared = agrees_with_the_lookup(&scene, &solid, 400, margin);
    assert!(compared > 150_000, "{compared}");
    // The area of the lookup's own solid set by a fine grid, against the polygons': the circle's
    // 31 texels of perimeter times the tolerance bound the difference, plus the grid's own.
    let fine = 1000;
    let counted = (0..fine * fine).filter(|k| solid_at(&scene, (k % fine) as f32 / fine as f32 + 0.5 / fine as f32, (k / fine) as f32 / fine as f32 + 0.5 / fine as f32)).count();
    let (polygons, lookup) = (area(&solid), counted as f64 / (fine * fine) as f64);
    let bound = (2.0 * std::f64::consts::PI * 5.0) * ARC_TOLERANCE / (n * n) as f64 + 4.0 / fine as f64 * 0.3;
    eprintln!("circle: polygons {polygons:.6}, lookup {lookup:.6}, bound {bound:.6}, {} triangles", solid.triangles.len());
    assert!((polygons - lookup).abs() < bound, "polygons {polygons}, lookup {lookup}");
}

#[test]
fn a_linear_checker_at_the_saddle_value_meets_at_the_saddle_points() {
    // Alphas 0 and 255 alternating, cutoff 0.5: every cell's saddle value is exactly the
    // cutoff, where the contour is the two lines through the cell's centre. Half is solid.
    let scene = square_scene(checker(8), sampler(Filter::Linear, Wrap::Repeat), 1.0, Affine2::IDENTITY);
    let solid = solid_mesh(&scene, 0, 1 << 20).unwrap();
    assert!((area(&solid) - 0.5).abs() < 1e-6, "area {}", area(&solid));
    agrees_with_the_lookup(&scene, &solid, 200, 2e-3);
}

#[test]
fn a_wholly_solid_or_empty_triangle_keeps_or_drops_its_own_vertices() {
    // Every texel solid: both triangles whole, with the mesh's own indices; every texel empty:
    // nothing.
    let scene = square_scene(image(4, |_, _| 255), sampler(Filter::Nearest, Wrap::Repeat), 1.0, Affine2::IDENTITY);
    let solid = solid_mesh(&scene, 0, 1 << 20).unwrap();
    assert_eq!(solid.triangles, scene.meshes[0].triangles, "a solid texture cuts nothing");
    let scene = square_scene(image(4, |_, _| 0), sampler(Filter::Nearest, Wrap::Repeat), 1.0, Affine2::IDENTITY);
    assert!(solid_mesh(&scene, 0, 1 << 20).unwrap().triangles.is_empty());
}

#[test]
fn past_the_budget_a_cut_out_casts_opaque() {
    // A 64² noise of solid and empty texels: thousands of pieces.
    let noise = image(64, |x, y| if (x.wrapping_mul(7919) ^ y.wrapping_mul(104_729)).count_ones() % 2 == 0 { 255 } else { 0 });
    let scene = square_scene(noise, sampler(Filter::Nearest, Wrap::Repeat), 1.0, Affine2::IDENTITY);
    assert_eq!(solid_mesh(&scene, 0, 200), Err(Exceeded::Triangles));
    let mut casts = mesh_casts(&scene, "test", Abilities { textured_translucency: false, blending: true });
    assert_eq!(casts, [Cast::Cutout]);
    let solids = cut_out(&scene, "test", &mut casts, 200);
    assert!(solids[0].is_none() && casts == [Cast::Opaque]);
    // Tiled a million times the triangles cover too many texels to scan.
    let scene = square_scene(checker(64), sampler(Filter::Nearest, Wrap::Repeat), 1000.0, Affine2::IDENTITY);
    assert!(matches!(solid_mesh(&scene, 0, 1000), Err(Exceeded::Texels(_))));
}

#[test]
fn translucent_casts_are_uniform_or_their_mean() {
    let mut scene = square_scene(image(2, |x, _| if x == 0 { 255 } else { 51 }), sampler(Filter::Nearest, Wrap::Repeat), 1.0, Affine2::IDENTITY);
    scene.materials[0].alpha_mode = AlphaMode::Blend;
    scene.materials[0].alpha = 0.5;
    let casts = |scene: &Scene, textured, blending| mesh_casts(scene, "test", Abilities { textured_translucency: textured, blending });
    assert_eq!(casts(&scene, true, true), [Cast::TexturedTranslucent]);
    // Mean alpha (1 + 0.2) / 2 = 0.6, times the factor 0.5: transmittance 0.7.
    let [Cast::Translucent(t)] = casts(&scene, false, true)[..] else { panic!() };
    assert!((t - 0.7).abs() < 1e-6, "{t}");
    assert_eq!(casts(&scene, false, false), [Cast::Opaque]);
    scene.materials[0].base_color_texture = None;
    assert_eq!(casts(&scene, false, true), [Cast::Translucent(0.5)]);
}

#[test]
fn the_budget_parameter_defaults_to_the_default_budget() {
    assert_eq!(super::CUTOUT_TRIANGLES.default.parse::<usize>().unwrap(), super::DEFAULT_CUTOUT_TRIANGLES);
}
