//! `foliage`: the textured, cut-out and translucent casters of issue 25 on one textured ground.
//!
//! - A tree: a trunk and three branches (opaque) under 140 leaf cards, `Mask` and double-sided,
//!   whose 64² texture is one leaf (alpha 255) on transparent texels (alpha 0), read linearly
//!   with clamped edges so that the cut-out follows the leaf's smooth outline.
//! - A 3 m picket fence: one double-sided `Mask` quad whose 64² texture (one metre of fence:
//!   four pointed slats and two rails, repeated three times) is read with nearest filters, so
//!   that its shadow has the texels' crisp steps; two opaque posts.
//! - Two overlapping translucent panes standing on the ground (`Blend`, alpha 0.5 and 0.35,
//!   untextured, double-sided): where both shadows fall the ground receives
//!   (1 − 0.5)(1 − 0.35) = 0.325 of the sun.
//! - A 16 m ground with a generated colour texture (two greens in 0.5 m squares, with noise),
//!   repeating every 2 m, mipmapped (glTF's default sampler).
//! - A sun 50° up (3 W/m², shadows falling toward −X and +Z, the camera's side) and a 0.5 m
//!   rect light 0.45 m above the back of the canopy (60 W/(m²·sr), 1.1 W/m² on the ground
//!   below it), for the leaves' soft shadows.
//!
//! Everything is generated from a fixed integer hash, so the scene is the same on every build.

use std::f32::consts::PI;

use glam::{Quat, Vec2, Vec3};

use super::{Builder, sun_direction};
use crate::model::{AreaShape, LightKind, Material, Mesh};
use crate::shapes;
use crate::texture::{AlphaMode, Filter, Image, Sampler, TextureRef, Wrap};

/// Leaf cards in the canopy of `foliage` (`foliage-N` has N).
pub(super) const LEAF_CARDS: u32 = 140;
/// The most leaf cards `foliage-N` makes (two triangles each).
pub const MAX_LEAF_CARDS: u64 = 1_000_000;
/// The side of each generated texture, in texels.
const TEXTURE_SIZE: u32 = 64;

/// The tree's trunk base and the canopy's centre and radii, metres.
const TREE: Vec3 = Vec3::new(1.5, 0.0, -1.5);
const CANOPY_CENTER: Vec3 = Vec3::new(1.5, 2.5, -1.5);
const CANOPY_RADII: Vec3 = Vec3::new(1.1, 0.75, 1.1);

/// Builds the scene (see the module docs) with `cards` leaf cards: [`LEAF_CARDS`] for
/// `foliage`, any other count for `foliage-N`, whose leaves are smaller by √(140 / N) a side so
/// that the canopy holds the same leaf area (about the same shadow, N times the cards to cast).
pub(super) fn foliage(cards: u32) -> crate::Scene {
    let name = if cards == LEAF_CARDS { "foliage".to_string() } else { format!("foliage-{cards}") };
    let mut b = Builder::new(&name);
    ground(&mut b);
    tree(&mut b, cards);
    fence(&mut b);
    panes(&mut b);
    b.light("sun", LightKind::Directional { ws_direction: sun_direction(50.0, -60.0), irradiance: Vec3::splat(3.0) });
    // Over the back of the canopy, facing down (u × v = X × Z = −Y), where the sun casts its
    // emitter into the canopy's own shadow.
    let shape = AreaShape::Rect { center: Vec3::new(2.0, 3.7, -2.37), u_half: Vec3::X * 0.25, v_half: Vec3::Z * 0.25 };
    b.area_light("rect light", shape, Vec3::splat(60.0));
    b.camera(Vec3::new(-0.9, 4.6, 7.4), Vec3::new(-0.6, 0.5, -0.4), 52.0, 0.1, 100.0);
    b.build()
}

/// A uniform value in [0, 1) from `seed` (Wellons' lowbias32 integer hash).
fn hash(seed: u32) -> f32 {
    let mut x = seed;
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    (x >> 8) as f32 / (1u32 << 24) as f32
}

/// An image of `n`² texels, each from `texel(u, v)` at its centre (u right, v down).
fn generated_image(name: &str, n: u32, texel: impl Fn(f32, f32, u32) -> [u8; 4]) -> Image {
    let mut rgba8 = Vec::with_capacity(4 * (n * n) as usize);
    for y in 0..n {
        for x in 0..n {
            rgba8.extend(texel((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32, y * n + x));
        }
    }
    Image::new(name, n, n, rgba8)
}

/// `rgb` (sRGB) brightened or darkened by up to `amount` levels by hash `seed`.
fn noisy(rgb: [u8; 3], amount: f32, seed: u32) -> [u8; 3] {
    let shift = (hash(seed) - 0.5) * 2.0 * amount;
    rgb.map(|c| (c as f32 + shift).clamp(0.0, 255.0) as u8)
}

/// One leaf, stem at the bottom, tip at the top: alpha 255 inside its outline, 0 outside
/// (where the colour is the leaf's too, so that linear filtering darkens no edge).
fn leaf_image() -> Image {
    generated_image("leaf", TEXTURE_SIZE, |u, v, i| {
        let (t, s) = (1.0 - v, (u - 0.5).abs());
        let along = (t - 0.14) / 0.83;
        let half_width = if (0.0..=1.0).contains(&along) { 0.4 * (PI * along).sin().powf(0.7) * (1.0 - 0.3 * along) } else { 0.0 };
        let stem = t < 0.16 && s < 0.035;
        let solid = s < half_width || stem;
        let [r, g, b] = if s < 0.02 { [150, 190, 90] } else { noisy([95, 150, 55], 12.0, i) };
        [r, g, b, if solid { 255 } else { 0 }]
    })
}

/// One metre of picket fence: four slats with pointed tops and two rails.
fn fence_image() -> Image {
    generated_image("fence", TEXTURE_SIZE, |u, v, i| {
        let across = (u * 4.0).fract();
        let slat = (0.2..0.8).contains(&across);
        let point = 0.06 + 0.12 * ((across - 0.5).abs() / 0.3);
        let rail = (0.25..0.32).contains(&v) || (0.72..0.79).contains(&v);
        let solid = (slat && v >= point) || rail;
        let [r, g, b] = noisy([200, 170, 130], 18.0, i / 3);
        [r, g, b, if solid { 255 } else { 0 }]
    })
}

/// Grass in two greens, in squares of a quarter of the image, with per-texel noise: `n`² texels.
pub(super) fn ground_image(n: u32) -> Image {
    generated_image("grass", n, |u, v, i| {
        let square = ((u * 4.0) as u32 + (v * 4.0) as u32) % 2;
        let base = if square == 0 { [150, 195, 110] } else { [175, 205, 120] };
        let [r, g, b] = noisy(base, 14.0, i);
        [r, g, b, 255]
    })
}

fn textured(b: &mut Builder, material: Material, image: Image, sampler: Sampler) -> usize {
    let image = b.image(image);
    b.push_material(Material { base_color_texture: Some(TextureRef::new(image, sampler)), ..material })
}

/// A flat quad `center ± u_half ± v_half` facing `u_half × v_half`, its texture coordinates
/// (0, 0) at `center − u_half + v_half` (the image's top left) and `uv_scale` at the opposite
/// corner.
fn card(name: &str, center: Vec3, u_half: Vec3, v_half: Vec3, uv_scale: Vec2, material: usize) -> Mesh {
    let normal = u_half.cross(v_half).normalize();
    Mesh {
        name: name.to_string(),
        ws_positions: vec![center - u_half - v_half, center + u_half - v_half, center + u_half + v_half, center - u_half + v_half],
        ws_normals: vec![normal; 4],
        uvs: Some(vec![Vec2::new(0.0, uv_scale.y), uv_scale, Vec2::new(uv_scale.x, 0.0), Vec2::ZERO]),
        lightmap_uvs: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material,
    }
}

fn ground(b: &mut Builder) {
    let sampler = Sampler::default();
    let material = textured(b, Material::diffuse("ground", Vec3::splat(0.9)), ground_image(TEXTURE_SIZE), sampler);
    let mut mesh = shapes::plane(Vec3::ZERO, Vec3::Y, 8.0).into_mesh("ground", material);
    // The texture repeats every 2 m.
    mesh.uvs = Some(mesh.ws_positions.iter().map(|p| Vec2::new(p.x, p.z) / 2.0).collect());
    b.push_mesh(mesh);
}

fn tree(b: &mut Builder, cards: u32) {
    let bark = b.material("bark", Vec3::new(0.45, 0.33, 0.22));
    b.mesh("trunk", shapes::cuboid(TREE + Vec3::Y * 1.1, Vec3::new(0.1, 1.1, 0.1), Quat::IDENTITY), bark);
    for k in 0..3 {
        let heading = k as f32 * 2.0 * PI / 3.0 + 0.4;
        let tilt = Quat::from_rotation_y(heading) * Quat::from_rotation_z(-0.8);
        let center = TREE + Vec3::Y * 1.7 + tilt * Vec3::Y * 0.45;
        b.mesh(&format!("branch {k}"), shapes::cuboid(center, Vec3::new(0.04, 0.45, 0.04), tilt), bark);
    }
    let sampler = Sampler { mag_filter: Filter::Linear, min_filter: Filter::Linear, mipmap_filter: Some(Filter::Linear), wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::ClampToEdge };
    let leaves = Material { alpha_mode: AlphaMode::Mask, double_sided: true, ..Material::diffuse("leaves", Vec3::ONE) };
    let leaves = textured(b, leaves, leaf_image(), sampler);
    // One mesh of every card: one draw and one BVH leaf set rather than 140 meshes.
    let mut canopy = Mesh { name: "leaves".to_string(), ws_positions: Vec::new(), ws_normals: Vec::new(), uvs: Some(Vec::new()), lightmap_uvs: None, triangles: Vec::new(), material: leaves };
    let scale = (LEAF_CARDS as f32 / cards as f32).sqrt();
    for i in 0..cards {
        let h = |k: u32| hash(8 * i + k);
        // A point in the canopy ellipsoid (cube-root radius: uniform in volume).
        let (z, phi) = (2.0 * h(0) - 1.0, 2.0 * PI * h(1));
        let direction = Vec3::new((1.0 - z * z).sqrt() * phi.cos(), z, (1.0 - z * z).sqrt() * phi.sin());
        let center = CANOPY_CENTER + CANOPY_RADII * direction * h(2).cbrt();
        let normal = Vec3::new(2.0 * h(3) - 1.0, 2.0 * h(4) - 1.0, 2.0 * h(5) - 1.0).try_normalize().unwrap_or(Vec3::Y);
        let u = Quat::from_axis_angle(normal, 2.0 * PI * h(6)) * normal.any_orthonormal_vector();
        let half = (0.17 + 0.05 * h(7)) * scale;
        let leaf = card("leaf", center, u * half, normal.cross(u) * half, Vec2::ONE, leaves);
        let base = canopy.ws_positions.len() as u32;
        canopy.triangles.extend(leaf.triangles.iter().map(|t| t.map(|i| base + i)));
        canopy.ws_positions.extend(leaf.ws_positions);
        canopy.ws_normals.extend(leaf.ws_normals);
        canopy.uvs.get_or_insert_default().extend(leaf.uvs.unwrap_or_default());
    }
    b.push_mesh(canopy);
}

fn fence(b: &mut Builder) {
    let sampler = Sampler { mag_filter: Filter::Nearest, min_filter: Filter::Nearest, mipmap_filter: Some(Filter::Nearest), wrap_s: Wrap::Repeat, wrap_t: Wrap::ClampToEdge };
    let pickets = Material { alpha_mode: AlphaMode::Mask, double_sided: true, ..Material::diffuse("fence", Vec3::ONE) };
    let pickets = textured(b, pickets, fence_image(), sampler);
    // 3 m wide and 1 m tall, facing +Z: the texture's metre of fence three times over.
    b.push_mesh(card("fence", Vec3::new(-1.9, 0.5, -0.9), Vec3::X * 1.5, Vec3::Y * 0.5, Vec2::new(3.0, 1.0), pickets));
    let wood = b.material("fence post", Vec3::new(0.5, 0.38, 0.26));
    for (k, x) in [-3.45, -0.35].into_iter().enumerate() {
        b.mesh(&format!("fence post {k}"), shapes::cuboid(Vec3::new(x, 0.55, -0.9), Vec3::new(0.05, 0.55, 0.05), Quat::IDENTITY), wood);
    }
}

fn panes(b: &mut Builder) {
    let panes = [("blue pane", Vec3::new(0.6, 0.8, 0.95), 0.5, Vec3::new(-1.7, 0.6, 0.7)), ("amber pane", Vec3::new(0.95, 0.75, 0.4), 0.35, Vec3::new(-1.3, 0.6, 1.1))];
    for (name, color, alpha, center) in panes {
        let glass = b.push_material(Material { alpha, alpha_mode: AlphaMode::Blend, double_sided: true, ..Material::diffuse(name, color) });
        b.push_mesh(card(name, center, Vec3::X * 0.6, Vec3::Y * 0.6, Vec2::ONE, glass));
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec4Swizzles;

    use super::*;
    use crate::validate::validate;

    fn scene() -> crate::Scene {
        validate(foliage(LEAF_CARDS)).unwrap()
    }

    fn material<'s>(scene: &'s crate::Scene, name: &str) -> &'s Material {
        scene.materials.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no material '{name}'"))
    }

    #[test]
    fn foliage_has_opaque_cut_out_and_translucent_casters_and_stays_small() {
        let scene = scene();
        assert!(scene.triangle_count() < 2_000, "{} triangles", scene.triangle_count());
        for name in ["leaves", "fence"] {
            let m = material(&scene, name);
            assert!(m.alpha_mode == AlphaMode::Mask && m.double_sided && m.base_color_texture.is_some(), "{name}: {m:?}");
            assert_eq!(m.uniform_transmittance(&scene.images), None, "{name}: its cut-out varies over the surface");
        }
        let ground = material(&scene, "ground");
        assert_eq!(ground.alpha_mode, AlphaMode::Opaque);
        assert_eq!(ground.base_color_texture.as_ref().map(|t| t.sampler), Some(Sampler::default()), "repeat, mipmapped");
        let panes = ["blue pane", "amber pane"].map(|name| material(&scene, name));
        assert!(panes.iter().all(|m| m.alpha_mode == AlphaMode::Blend && m.double_sided && m.base_color_texture.is_none()));
        let transmittances = panes.map(|m| m.uniform_transmittance(&scene.images).unwrap());
        assert_eq!(transmittances, [0.5, 0.65]);
        assert!((transmittances[0] * transmittances[1] - 0.325).abs() < 1e-6);
        assert!(!scene.materials.iter().any(|m| m.name.ends_with("(untextured)")), "every textured mesh has its coordinates");
    }

    #[test]
    fn foliage_n_has_n_leaf_cards_holding_the_same_leaf_area() {
        let area = |scene: &crate::Scene| {
            let leaves = scene.meshes.iter().find(|m| m.name == "leaves").unwrap();
            let p = &leaves.ws_positions;
            let area: f32 = leaves.triangles.iter().map(|t| (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]).length() / 2.0).sum();
            (leaves.triangles.len(), area)
        };
        let (triangles, base) = area(&scene());
        assert_eq!(triangles, 2 * LEAF_CARDS as usize);
        for (name, cards) in [("foliage-20k", 20_000), ("foliage-1", 1)] {
            let scene = validate(super::super::by_name(name).unwrap()).unwrap();
            assert_eq!(scene.name, format!("foliage-{cards}"));
            let (triangles, leaf_area) = area(&scene);
            assert_eq!(triangles, 2 * cards);
            // Each card's size is hashed, so the totals agree in the mean: within 15 % for 1 card.
            let tolerance = if cards == 1 { 0.15 } else { 0.02 };
            assert!((leaf_area / base - 1.0).abs() < tolerance, "{name}: {leaf_area} m² of leaves against {base}");
        }
        for bad in ["foliage-0", "foliage-", "foliage-2m", "foliage-x"] {
            assert!(super::super::by_name(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn the_leaf_texture_has_holes_and_solid_parts() {
        let leaf = leaf_image();
        let alphas: Vec<u8> = leaf.rgba8.chunks_exact(4).map(|t| t[3]).collect();
        let solid = alphas.iter().filter(|&&a| a == 255).count() as f32 / alphas.len() as f32;
        let holes = alphas.iter().filter(|&&a| a == 0).count() as f32 / alphas.len() as f32;
        assert!(solid > 0.25 && holes > 0.25 && solid + holes == 1.0, "solid {solid}, holes {holes}");
        let n = TEXTURE_SIZE;
        assert_eq!(leaf.texel_alpha(n / 2, n / 2), 1.0, "the leaf's middle");
        assert_eq!([(0, 0), (n - 1, 0), (0, n - 1), (n - 1, n - 1)].map(|(x, y)| leaf.texel_alpha(x, y)), [0.0; 4], "the corners");
    }

    /// Where the sun casts point `p` on the ground (y = 0).
    fn sun_shadow(scene: &crate::Scene, p: Vec3) -> Vec3 {
        let LightKind::Directional { ws_direction, .. } = scene.lights[0].kind else { panic!("the first light is the sun") };
        p - ws_direction * (p.y / ws_direction.y)
    }

    #[test]
    fn the_main_camera_sees_the_leaf_fence_and_pane_shadows_on_the_ground() {
        let scene = scene();
        let camera = &scene.cameras[0];
        let clip_from_world = camera.clip_from_camera(1.0) * camera.world_from_camera.inverse();
        let in_view = |p: Vec3| {
            let clip = clip_from_world * p.extend(1.0);
            let ndc = clip.xy() / clip.w;
            clip.w > 0.0 && ndc.abs().max_element() < 0.95 && p.x.abs() < 8.0 && p.z.abs() < 8.0
        };
        let mesh = |name: &str| scene.meshes.iter().find(|m| m.name == name).unwrap();
        let leaves = mesh("leaves");
        assert_eq!(leaves.triangles.len() as u32, 2 * LEAF_CARDS);
        // Each card's four corners.
        let cards: Vec<Vec3> = leaves.ws_positions.chunks_exact(4).map(|c| c.iter().sum::<Vec3>() / 4.0).collect();
        let seen = cards.iter().filter(|&&c| in_view(sun_shadow(&scene, c))).count();
        assert!(seen == cards.len(), "{seen} of {} leaf card shadows are in view", cards.len());
        assert!(mesh("fence").ws_positions.iter().all(|&p| in_view(sun_shadow(&scene, p))), "the fence's shadow is in view");
        // The rect light's emitter casts its sun shadow into the middle of the canopy's.
        let emitter = sun_shadow(&scene, mesh("rect light").area_weighted_centroid());
        assert!(emitter.distance(sun_shadow(&scene, CANOPY_CENTER)) < 0.05, "{emitter}");
        // Ground points whose ray to the sun crosses both panes: their shadows overlap.
        let panes = ["blue pane", "amber pane"].map(mesh);
        let LightKind::Directional { ws_direction, .. } = scene.lights[0].kind else { unreachable!() };
        let crosses = |pane: &Mesh, g: Vec3| {
            let z = pane.ws_positions[0].z;
            let hit = g - ws_direction * ((z - g.z) / -ws_direction.z);
            let (lo, hi) = pane.ws_positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            hit.x > lo.x && hit.x < hi.x && hit.y > lo.y && hit.y < hi.y
        };
        let grid = (-60..60).flat_map(|i| (-60..60).map(move |k| Vec3::new(i as f32 * 0.05, 0.0, k as f32 * 0.05)));
        let overlap: Vec<Vec3> = grid.filter(|&g| panes.iter().all(|p| crosses(p, g))).collect();
        assert!(overlap.len() > 20, "{} ground points under both panes' shadows", overlap.len());
        assert!(overlap.iter().all(|&g| in_view(g)));
    }
}
