//! Deterministic built-in scenes (metres, +Y up, ambient 0, one camera named "main").
//!
//! Radiometric values are chosen so that a render at exposure 1 is well exposed: directly lit
//! ground has radiance L = ρ/π · E of roughly 0.2–0.8 (ρ albedo, E irradiance).

mod foliage;

pub use foliage::MAX_LEAF_CARDS;

use std::f32::consts::PI;
use std::path::Path;

use glam::{Quat, Vec3};

use crate::model::{AreaLight, AreaShape, Camera, Light, LightKind, Material, Mesh, Projection, Scene};
use crate::shapes::{self, Geometry};
use crate::texture::Image;

/// Names accepted by [`by_name`], in a stable order.
pub const NAMES: &[&str] =
    &["plane-sphere", "columns", "spot-room", "area-light", "cornell", "mesh-on-plane", "mesh-on-plane-loop3", "foliage"];

/// Families of built-in scenes named by a parameter, for `penumbra scene list` and errors:
/// `sphere-box-N` is [`sphere_box`] with N triangles (a count, or with k or m: 100k, 1m) under a
/// sun; `sphere-box-point-N` the same under a point light; `sphere-box-textured-N` the sun's
/// with a 1024² colour texture on the ground (the cost of textures in the G-buffer);
/// `foliage-N` is `foliage` with N smaller leaf cards (the cost of cut-outs per caster).
pub const FAMILIES: &[&str] = &["sphere-box-N", "sphere-box-point-N", "sphere-box-textured-N", "foliage-N"];

/// The largest triangle count `sphere-box-N` makes (a 50 M-triangle sphere is ~2 GB of mesh).
pub const MAX_SPHERE_BOX_TRIANGLES: u64 = 50_000_000;

/// The Stanford bunny (see `scenes/bunny/LICENSE.md`), embedded so the binary is self-contained.
const BUNNY_PLY: &[u8] = include_bytes!("../../../scenes/bunny/bunny.ply");

/// A built-in scene by name (see [`NAMES`]).
pub fn by_name(name: &str) -> Option<Scene> {
    Some(match name {
        "plane-sphere" => plane_sphere(),
        "columns" => columns(),
        "spot-room" => spot_room(),
        "area-light" => area_light(),
        "cornell" => cornell(),
        "mesh-on-plane" => mesh_on_plane(),
        // The benchmark scene: the bunny Loop-subdivided three times, 235 136 triangles.
        "mesh-on-plane-loop3" => crate::subdivide::subdivided_bunny_scene(3),
        // Textures, cut-outs and translucent casters (issue 25): see [`foliage`].
        "foliage" => foliage::foliage(foliage::LEAF_CARDS),
        _ => {
            if let Some(count) = name.strip_prefix("sphere-box-point-") {
                sphere_box(triangle_count(count)?, BenchLight::Point)
            } else if let Some(count) = name.strip_prefix("sphere-box-textured-") {
                sphere_box_textured(triangle_count(count)?)
            } else if let Some(count) = name.strip_prefix("foliage-") {
                foliage::foliage(scaled_count(count).filter(|n| (1..=foliage::MAX_LEAF_CARDS).contains(n))? as u32)
            } else {
                sphere_box(name.strip_prefix("sphere-box-").and_then(triangle_count)?, BenchLight::Sun)
            }
        }
    })
}

/// A sphere-box triangle count ([`scaled_count`]); `None` beyond
/// [`MAX_SPHERE_BOX_TRIANGLES`] or below 100.
fn triangle_count(text: &str) -> Option<u64> {
    scaled_count(text).filter(|n| (100..=MAX_SPHERE_BOX_TRIANGLES).contains(n))
}

/// "100k" → 100 000, "1m" → 1 000 000, "2500" → 2 500.
fn scaled_count(text: &str) -> Option<u64> {
    let (digits, scale) = match text.as_bytes().last()? {
        b'k' | b'K' => (&text[..text.len() - 1], 1_000),
        b'm' | b'M' => (&text[..text.len() - 1], 1_000_000),
        _ => (text, 1),
    };
    digits.parse::<u64>().ok()?.checked_mul(scale)
}

/// The performance benchmark's scene (issue 17), the one its peers render too: a 20 m ground, a
/// 1.5 m box and a unit sphere tessellated so that the scene has about `triangles` triangles
/// (the sphere takes all but the ground's 2 and the box's 12), under a sun 50° up (3 W/m²) or a
/// point light 6.5 m from the sphere's top, about as bright there.
pub fn sphere_box(triangles: u64, light: BenchLight) -> Scene {
    let name = match light {
        BenchLight::Sun => format!("sphere-box-{triangles}"),
        BenchLight::Point => format!("sphere-box-point-{triangles}"),
    };
    let mut b = Builder::new(&name);
    ground(&mut b, 10.0);
    // A UV sphere of `segments` = 2 · rings has 2 · segments · (rings − 1) triangles.
    let sphere_triangles = triangles.saturating_sub(14).max(16) as f64;
    let rings = (1.0f64 + (sphere_triangles / 4.0).sqrt()).round().max(3.0) as u32;
    let segments = ((sphere_triangles / (2.0 * (rings - 1) as f64)).round() as u32).max(3);
    let sphere = b.material("sphere", Vec3::new(0.8, 0.35, 0.25));
    b.mesh("sphere", shapes::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, segments, rings), sphere);
    let block = b.material("box", Vec3::new(0.3, 0.45, 0.8));
    b.mesh("box", shapes::cuboid(Vec3::new(-2.5, 0.75, 0.5), Vec3::splat(0.75), Quat::from_rotation_y(0.5)), block);
    match light {
        BenchLight::Sun => b.light("sun", LightKind::Directional { ws_direction: sun_direction(50.0, 30.0), irradiance: Vec3::splat(3.0) }),
        BenchLight::Point => b.light("point", LightKind::Point { ws_position: Vec3::new(2.5, 7.0, 3.0), intensity: Vec3::splat(120.0) }),
    }
    b.camera(Vec3::new(0.0, 4.5, 9.0), Vec3::new(-0.5, 0.8, 0.0), 45.0, 0.1, 100.0);
    b.build()
}

/// [`sphere_box`] under its sun with the ground's colour from a 1024² grass texture (trilinear,
/// repeated every 2 m): the scene of the G-buffer's cost with textures against factors.
pub fn sphere_box_textured(triangles: u64) -> Scene {
    let mut scene = sphere_box(triangles, BenchLight::Sun);
    scene.name = format!("sphere-box-textured-{triangles}");
    scene.images.push(foliage::ground_image(1024));
    let ground = scene.meshes.iter_mut().find(|m| m.name == "ground").expect("sphere_box has a ground");
    ground.uvs = Some(ground.ws_positions.iter().map(|p| glam::Vec2::new(p.x, p.z) / 2.0).collect());
    let material = &mut scene.materials[ground.material];
    material.base_color = Vec3::splat(0.9);
    material.base_color_texture = Some(crate::texture::TextureRef::new(0, crate::texture::Sampler::default()));
    scene
}

/// The light of [`sphere_box`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchLight {
    Sun,
    Point,
}

/// A perspective camera named "auto" whose 45° vertical field of view fits the bounding
/// sphere of the scene, looking from the front (+Z) and slightly above; for files without one.
pub fn auto_camera(scene: &Scene) -> Camera {
    let yfov = PI / 4.0;
    let bounds = scene.bounds();
    let (ws_center, radius) = if bounds.is_empty() {
        (Vec3::ZERO, 1.0)
    } else {
        (bounds.center(), (0.5 * bounds.extent().length()).max(1e-3))
    };
    // The sphere touches the frustum's top and bottom planes at this distance.
    let distance = radius / (0.5 * yfov).sin();
    let ws_eye = ws_center + distance * Vec3::new(0.0, 0.3, 1.0).normalize();
    let projection = Projection::Perspective {
        yfov,
        aspect: None,
        znear: 0.5 * (distance - radius),
        zfar: Some(distance + 2.0 * radius),
    };
    Camera::look_at("auto", ws_eye, ws_center, Vec3::Y, projection)
}

/// Accumulates a scene; area lights and their emitter meshes are added together.
struct Builder {
    scene: Scene,
}

impl Builder {
    fn new(name: &str) -> Self {
        Builder { scene: Scene { name: name.to_string(), ..Default::default() } }
    }

    fn material(&mut self, name: &str, base_color: Vec3) -> usize {
        self.push_material(Material::diffuse(name, base_color))
    }

    fn push_material(&mut self, material: Material) -> usize {
        self.scene.materials.push(material);
        self.scene.materials.len() - 1
    }

    fn image(&mut self, image: Image) -> usize {
        self.scene.images.push(image);
        self.scene.images.len() - 1
    }

    fn mesh(&mut self, name: &str, geometry: Geometry, material: usize) {
        self.push_mesh(geometry.into_mesh(name, material));
    }

    fn push_mesh(&mut self, mesh: Mesh) {
        self.scene.meshes.push(mesh);
    }

    fn light(&mut self, name: &str, kind: LightKind) {
        self.scene.lights.push(Light { name: name.to_string(), kind });
    }

    /// A single-sided area light: its emitter mesh (black, emitting `radiance`) and the light.
    fn area_light(&mut self, name: &str, shape: AreaShape, radiance: Vec3) {
        let emitter =
            Material { name: name.to_string(), base_color: Vec3::ZERO, emission: radiance, double_sided: false, ..Default::default() };
        self.scene.materials.push(emitter);
        let (ws_positions, ws_normals, triangles) = shapes::area_light_mesh(&shape);
        let geometry = Geometry { ws_positions, ws_normals, triangles };
        self.mesh(name, geometry, self.scene.materials.len() - 1);
        let area = AreaLight { shape, radiance, two_sided: false, mesh: self.scene.meshes.len() - 1 };
        self.light(name, LightKind::Area(area));
    }

    fn camera(&mut self, ws_eye: Vec3, ws_target: Vec3, yfov_degrees: f32, znear: f32, zfar: f32) {
        let projection =
            Projection::Perspective { yfov: yfov_degrees.to_radians(), aspect: None, znear, zfar: Some(zfar) };
        self.scene.cameras.push(Camera::look_at("main", ws_eye, ws_target, Vec3::Y, projection));
    }

    fn build(self) -> Scene {
        self.scene
    }
}

/// A grey single-sided ground square of side `2 · half_size` at y = 0, facing +Y.
fn ground(b: &mut Builder, half_size: f32) {
    let grey = b.material("ground", Vec3::splat(0.8));
    b.mesh("ground", shapes::plane(Vec3::ZERO, Vec3::Y, half_size), grey);
}

/// Direction of light travelling from a sun at `elevation` above the horizon and `azimuth`
/// (both degrees; azimuth 0 is the sun in the +X direction, 90 in +Z).
fn sun_direction(elevation: f32, azimuth: f32) -> Vec3 {
    let (e, a) = (elevation.to_radians(), azimuth.to_radians());
    -Vec3::new(e.cos() * a.cos(), e.sin(), e.cos() * a.sin())
}

/// Ground, unit sphere, 1.5 m box, point light of 100 W/sr at (3, 6, 2): E = 1.75 W/m² at the
/// origin (L ≈ 0.45), 2.8 W/m² below the light.
fn plane_sphere() -> Scene {
    let mut b = Builder::new("plane-sphere");
    ground(&mut b, 10.0);
    let sphere = b.material("sphere", Vec3::new(0.8, 0.35, 0.25));
    b.mesh("sphere", shapes::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 48, 24), sphere);
    let block = b.material("box", Vec3::new(0.3, 0.45, 0.8));
    b.mesh("box", shapes::cuboid(Vec3::new(-2.5, 0.75, 0.5), Vec3::splat(0.75), Quat::from_rotation_y(0.5)), block);
    b.light("point", LightKind::Point { ws_position: Vec3::new(3.0, 6.0, 2.0), intensity: Vec3::splat(100.0) });
    b.camera(Vec3::new(0.0, 4.5, 9.0), Vec3::new(-0.5, 0.8, 0.0), 45.0, 0.1, 100.0);
    b.build()
}

/// A 200 m ground with a 6 × 6 grid of 0.3 × 6 × 0.3 m columns 6 m apart, lit by a sun 10°
/// above the horizon (irradiance 5 W/m² facing it, so the ground gets 0.87 W/m², L ≈ 0.22):
/// 34 m shadows only a few texels wide.
fn columns() -> Scene {
    let mut b = Builder::new("columns");
    ground(&mut b, 100.0);
    let stone = b.material("column", Vec3::splat(0.7));
    for row in 0..6 {
        for col in 0..6 {
            let ws_center = Vec3::new(-15.0 + 6.0 * col as f32, 3.0, -15.0 + 6.0 * row as f32);
            let geometry = shapes::cuboid(ws_center, Vec3::new(0.15, 3.0, 0.15), Quat::IDENTITY);
            b.mesh(&format!("column {row} {col}"), geometry, stone);
        }
    }
    b.light("sun", LightKind::Directional { ws_direction: sun_direction(10.0, 30.0), irradiance: Vec3::splat(5.0) });
    b.camera(Vec3::new(0.0, 1.7, 26.0), Vec3::new(0.0, 1.0, 0.0), 50.0, 0.1, 400.0);
    b.build()
}

/// A closed 8 × 4 × 8 m room (inward-facing quads) with two boxes and a sphere, lit by a
/// 100 W/sr spot (inner 20°, outer 30°) near the ceiling aimed down across the room: about
/// 2 W/m² at the aim point (L ≈ 0.5).
fn spot_room() -> Scene {
    let mut b = Builder::new("spot-room");
    let (min, max) = (Vec3::new(-4.0, 0.0, -4.0), Vec3::new(4.0, 4.0, 4.0));
    let c = |x: usize, y: usize, z: usize| Vec3::new([min.x, max.x][x], [min.y, max.y][y], [min.z, max.z][z]);
    let walls = [
        ("floor", [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)], Vec3::Y),
        ("ceiling", [c(0, 1, 0), c(1, 1, 0), c(1, 1, 1), c(0, 1, 1)], -Vec3::Y),
        ("wall -x", [c(0, 0, 0), c(0, 1, 0), c(0, 1, 1), c(0, 0, 1)], Vec3::X),
        ("wall +x", [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)], -Vec3::X),
        ("wall -z", [c(0, 0, 0), c(1, 0, 0), c(1, 1, 0), c(0, 1, 0)], Vec3::Z),
        ("wall +z", [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)], -Vec3::Z),
    ];
    let floor = b.material("floor", Vec3::splat(0.8));
    let wall = b.material("wall", Vec3::splat(0.7));
    for (name, corners, facing) in walls {
        b.mesh(name, shapes::quad_corners(corners, facing), if name == "floor" { floor } else { wall });
    }
    let object = b.material("object", Vec3::new(0.75, 0.7, 0.5));
    b.mesh("box", shapes::cuboid(Vec3::new(1.5, 0.5, -1.0), Vec3::splat(0.5), Quat::from_rotation_y(0.3)), object);
    b.mesh("pillar", shapes::cuboid(Vec3::new(-1.5, 1.0, -1.5), Vec3::new(0.4, 1.0, 0.4), Quat::IDENTITY), object);
    b.mesh("sphere", shapes::uv_sphere(Vec3::new(0.3, 0.6, 1.0), 0.6, 48, 24), object);
    let ws_position = Vec3::new(-2.5, 3.8, 2.5);
    b.light(
        "spot",
        LightKind::Spot {
            ws_position,
            ws_direction: (Vec3::new(0.5, 0.0, -0.5) - ws_position).normalize(),
            intensity: Vec3::splat(100.0),
            inner_cone: 20f32.to_radians(),
            outer_cone: 30f32.to_radians(),
        },
    );
    b.camera(Vec3::new(3.2, 2.4, 3.5), Vec3::new(0.0, 0.5, -0.5), 60.0, 0.05, 30.0);
    b.build()
}

/// Ground, box and sphere under a 1 × 1 m rectangular light at 3 m facing down with radiance
/// 20 W/(m²·sr): E ≈ L·A/h² = 2.2 W/m² below it (L ≈ 0.56), soft shadows.
fn area_light() -> Scene {
    let mut b = Builder::new("area-light");
    ground(&mut b, 10.0);
    let object = b.material("object", Vec3::new(0.75, 0.7, 0.5));
    b.mesh("box", shapes::cuboid(Vec3::new(-1.2, 0.5, 0.0), Vec3::splat(0.5), Quat::from_rotation_y(0.4)), object);
    b.mesh("sphere", shapes::uv_sphere(Vec3::new(1.2, 0.7, 0.3), 0.7, 48, 24), object);
    // u × v = X × Z = -Y: the light faces the ground.
    let shape = AreaShape::Rect { center: Vec3::new(0.0, 3.0, 0.0), u_half: Vec3::X * 0.5, v_half: Vec3::Z * 0.5 };
    b.area_light("rect light", shape, Vec3::splat(20.0));
    b.camera(Vec3::new(0.0, 3.5, 7.0), Vec3::new(0.0, 0.7, 0.0), 45.0, 0.1, 100.0);
    b.build()
}

/// Millimetres to metres.
fn mm(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z) * 1e-3
}

/// The Cornell box from the published measurements (Cornell University Program of Computer
/// Graphics, "Cornell Box Data", graphics.cornell.edu/online/box/data.html), millimetres
/// converted to metres: a 0.556 m box, open at the front (z = 0), +X to the camera's left.
/// Its 130 × 105 mm light hangs 1 mm under the ceiling, radiance 45 W/(m²·sr): ≈ 2 W/m² on
/// the floor below (L ≈ 0.47). RGB reflectances are the usual approximations of the measured
/// spectra. The camera is the published one: (278, 273, -800) mm looking +Z, 35 mm lens on a
/// 25 mm film (39.3° field of view).
fn cornell() -> Scene {
    let mut b = Builder::new("cornell");
    let white = b.material("white", Vec3::new(0.725, 0.71, 0.68));
    let red = b.material("red", Vec3::new(0.63, 0.065, 0.05));
    let green = b.material("green", Vec3::new(0.14, 0.45, 0.091));
    let walls = [
        ("floor", [mm(552.8, 0.0, 0.0), mm(0.0, 0.0, 0.0), mm(0.0, 0.0, 559.2), mm(549.6, 0.0, 559.2)], Vec3::Y, white),
        (
            "ceiling",
            [mm(556.0, 548.8, 0.0), mm(556.0, 548.8, 559.2), mm(0.0, 548.8, 559.2), mm(0.0, 548.8, 0.0)],
            -Vec3::Y,
            white,
        ),
        (
            "back wall",
            [mm(549.6, 0.0, 559.2), mm(0.0, 0.0, 559.2), mm(0.0, 548.8, 559.2), mm(556.0, 548.8, 559.2)],
            -Vec3::Z,
            white,
        ),
        (
            "right wall",
            [mm(0.0, 0.0, 559.2), mm(0.0, 0.0, 0.0), mm(0.0, 548.8, 0.0), mm(0.0, 548.8, 559.2)],
            Vec3::X,
            green,
        ),
        (
            "left wall",
            [mm(552.8, 0.0, 0.0), mm(549.6, 0.0, 559.2), mm(556.0, 548.8, 559.2), mm(556.0, 548.8, 0.0)],
            -Vec3::X,
            red,
        ),
    ];
    for (name, corners, facing, material) in walls {
        b.mesh(name, shapes::quad_corners(corners, facing), material);
    }
    let block = |footprint: [(f32, f32); 4], height: f32| {
        shapes::hexahedron(footprint.map(|(x, z)| mm(x, 0.0, z)), footprint.map(|(x, z)| mm(x, height, z)))
    };
    b.mesh("short block", block([(130.0, 65.0), (82.0, 225.0), (240.0, 272.0), (290.0, 114.0)], 165.0), white);
    b.mesh("tall block", block([(423.0, 247.0), (265.0, 296.0), (314.0, 456.0), (472.0, 406.0)], 330.0), white);
    // u × v = X × Z = -Y: the light faces the floor.
    let shape =
        AreaShape::Rect { center: mm(278.0, 547.8, 279.5), u_half: mm(65.0, 0.0, 0.0), v_half: mm(0.0, 0.0, 52.5) };
    b.area_light("ceiling light", shape, Vec3::splat(45.0));
    let yfov = 2.0 * (12.5f32 / 35.0).atan();
    b.camera(mm(278.0, 273.0, -800.0), mm(278.0, 273.0, 0.0), yfov.to_degrees(), 0.01, 10.0);
    b.build()
}

/// The Stanford bunny scaled to 1.5 m tall, standing on the ground at the origin with smooth
/// normals, under a 90 W/sr point light at (2, 5, 3): E = 1.9 W/m² at the origin (L ≈ 0.49).
pub(crate) fn mesh_on_plane() -> Scene {
    let mut b = Builder::new("mesh-on-plane");
    ground(&mut b, 10.0);
    let fur = b.material("bunny", Vec3::new(0.8, 0.75, 0.7));
    b.mesh("bunny", bunny(1.5), fur);
    b.light("point", LightKind::Point { ws_position: Vec3::new(2.0, 5.0, 3.0), intensity: Vec3::splat(90.0) });
    b.camera(Vec3::new(0.5, 1.8, 4.5), Vec3::new(0.0, 0.7, 0.0), 40.0, 0.1, 100.0);
    b.build()
}

/// The embedded bunny, `height` tall, its feet on y = 0 and centred on the Y axis, wound so
/// that its faces point outward (positive signed volume), with area-weighted smooth normals.
fn bunny(height: f32) -> Geometry {
    let ply =
        crate::ply_load::parse(BUNNY_PLY, Path::new("scenes/bunny/bunny.ply")).expect("the embedded bunny parses");
    let mut bounds = crate::model::Bounds::EMPTY;
    ply.positions.iter().for_each(|&p| bounds.grow(p));
    let scale = height / bounds.extent().y;
    let offset = Vec3::new(bounds.center().x, bounds.min.y, bounds.center().z);
    let ws_positions: Vec<Vec3> = ply.positions.iter().map(|&p| (p - offset) * scale).collect();
    let mut triangles = ply.triangles;
    if signed_volume(&ws_positions, &triangles) < 0.0 {
        triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    let ws_normals = shapes::smooth_normals(&ws_positions, &triangles);
    Geometry { ws_positions, ws_normals, triangles }
}

/// Σ a · (b × c) / 6 about the centroid: the enclosed volume, positive when the faces wind
/// counter-clockwise seen from outside (divergence theorem).
fn signed_volume(ws_positions: &[Vec3], triangles: &[[u32; 3]]) -> f32 {
    let centroid = ws_positions.iter().sum::<Vec3>() / ws_positions.len() as f32;
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| ws_positions[i as usize] - centroid);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[cfg(test)]
mod tests {
    #[test]
    fn sphere_box_has_the_triangles_its_name_asks_for() {
        let cases = [("sphere-box-10k", 10_000u64), ("sphere-box-100k", 100_000), ("sphere-box-1m", 1_000_000), ("sphere-box-2500", 2_500), ("sphere-box-point-100k", 100_000)];
        for (name, triangles) in cases {
            let scene = by_name(name).unwrap_or_else(|| panic!("{name}"));
            let count: usize = scene.meshes.iter().map(|m| m.triangles.len()).sum();
            assert!((count as f64 / triangles as f64 - 1.0).abs() < 0.01, "{name}: {count} triangles");
            let point = matches!(scene.lights[..], [super::Light { kind: super::LightKind::Point { .. }, .. }]);
            assert_eq!(point, name.contains("point"), "{name}: {:?}", scene.lights);
        }
        for bad in ["sphere-box-", "sphere-box-99", "sphere-box-1x", "sphere-box-51m", "sphere-box--5", "sphere-box-point-", "sphere-box-point-99", "sphere-box-textured-9"] {
            assert!(by_name(bad).is_none(), "{bad}");
        }
        // The textured one differs only by its ground's texture.
        let (plain, textured) = (by_name("sphere-box-10k").unwrap(), validate(by_name("sphere-box-textured-10k").unwrap()).unwrap());
        assert_eq!(plain.meshes.iter().map(|m| m.triangles.len()).sum::<usize>(), textured.meshes.iter().map(|m| m.triangles.len()).sum::<usize>());
        let ground = textured.meshes.iter().find(|m| m.name == "ground").unwrap();
        assert!(textured.materials[ground.material].base_color_texture.is_some() && ground.uvs.is_some());
        assert_eq!((textured.images[0].width, textured.images[0].height), (1024, 1024));
    }

    use super::*;
    use crate::validate::validate;

    #[test]
    fn every_named_scene_builds_validates_and_has_a_main_camera() {
        for &name in NAMES {
            let scene = by_name(name).unwrap_or_else(|| panic!("{name} is listed but not built"));
            let triangles = scene.triangle_count();
            let scene = validate(scene).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(scene.triangle_count(), triangles, "{name}: validation dropped triangles");
            assert_eq!(scene.cameras.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["main"]);
            assert_eq!(scene.ambient, Vec3::ZERO);
            assert!(!scene.lights.is_empty(), "{name} has no light");
        }
        assert!(by_name("no-such-scene").is_none());
    }

    /// A material's base color times its texture's mean (linear) colour.
    fn mean_albedo(scene: &Scene, material: usize) -> Vec3 {
        let material = &scene.materials[material];
        let Some(texture) = &material.base_color_texture else { return material.base_color };
        let image = &scene.images[texture.image];
        let texels = (0..image.height).flat_map(|y| (0..image.width).map(move |x| (x, y)));
        let sum: Vec3 = texels.map(|(x, y)| image.texel(x, y).truncate()).sum();
        material.base_color * sum / (image.width * image.height) as f32
    }

    /// Unshadowed radiance ρ/π · Σ E of the ground (y = 0) below the centre of each scene:
    /// the exposure promise of the module docs.
    #[test]
    fn lit_ground_below_the_scene_centre_is_well_exposed() {
        use crate::radiometry::{area_light_irradiance, lambertian_radiance, punctual_irradiance};
        for &name in NAMES {
            let scene = by_name(name).unwrap();
            let ground = scene.meshes.iter().find(|m| m.name == "ground" || m.name == "floor").unwrap();
            let ws_p = scene.bounds().center() * Vec3::new(1.0, 0.0, 1.0);
            let irradiance: Vec3 = scene
                .lights
                .iter()
                .map(|l| match &l.kind {
                    LightKind::Area(area) => area_light_irradiance(area, &scene.meshes[area.mesh], ws_p, Vec3::Y),
                    kind => punctual_irradiance(kind, ws_p, Vec3::Y).unwrap(),
                })
                .sum();
            let radiance = lambertian_radiance(mean_albedo(&scene, ground.material), irradiance).max_element();
            assert!((0.2..=0.8).contains(&radiance), "{name}: ground radiance {radiance} at {ws_p}");
        }
    }

    #[test]
    fn area_lights_reference_their_emissive_mesh() {
        for name in ["area-light", "cornell"] {
            let scene = by_name(name).unwrap();
            let LightKind::Area(area) = &scene.lights[0].kind else { panic!("{name}: expected an area light") };
            let material = &scene.materials[scene.meshes[area.mesh].material];
            assert_eq!(material.emission, area.radiance);
            let AreaShape::Rect { u_half, v_half, .. } = area.shape else { panic!("expected a rect light") };
            assert!(u_half.cross(v_half).normalize().dot(-Vec3::Y) > 0.999, "{name}: the light must face down");
        }
    }

    #[test]
    fn bunny_is_1_5_m_tall_on_the_ground_and_faces_outward() {
        let g = bunny(1.5);
        let mut bounds = crate::model::Bounds::EMPTY;
        g.ws_positions.iter().for_each(|&p| bounds.grow(p));
        assert!((bounds.extent().y - 1.5).abs() < 1e-4 && bounds.min.y.abs() < 1e-6);
        assert!(signed_volume(&g.ws_positions, &g.triangles) > 0.0);
        let centroid = g.ws_positions.iter().sum::<Vec3>() / g.ws_positions.len() as f32;
        let outward = g
            .triangles
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| g.ws_positions[i as usize]);
                shapes::face_normal(a, b, c).dot((a + b + c) / 3.0 - centroid) > 0.0
            })
            .count();
        assert!(
            outward as f32 > 0.7 * g.triangles.len() as f32,
            "{outward} of {} faces point outward",
            g.triangles.len()
        );
    }

    #[test]
    fn auto_camera_sees_the_whole_bounding_sphere() {
        let scene = by_name("plane-sphere").unwrap();
        let camera = auto_camera(&scene);
        let bounds = scene.bounds();
        let radius = 0.5 * bounds.extent().length();
        let to_center = bounds.center() - camera.ws_position();
        let view_dir = -camera.world_from_camera.z_axis.truncate();
        assert!(to_center.normalize().dot(view_dir) > 0.9999, "the camera looks at the centre");
        let Projection::Perspective { yfov, znear, zfar, .. } = camera.projection else { panic!("perspective") };
        assert!((radius / to_center.length() - (0.5 * yfov).sin()).abs() < 1e-4);
        assert!(znear < to_center.length() - radius && zfar.unwrap() > to_center.length() + radius);
        assert!(camera.ws_position().z > bounds.center().z && camera.ws_position().y > bounds.center().y);
    }
}
