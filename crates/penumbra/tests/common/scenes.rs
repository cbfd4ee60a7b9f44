//! The test scenes by name: the built-in ones, and the ones the tests derive from them or build.
//! The bounds table (tests/reference_bounds.txt) names scenes from here; a scene that only one
//! property test renders stays beside that test, built with the helpers below.

use glam::{Quat, Vec3};
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{Camera, Light, LightKind, Material, Projection, Scene, builtin};

/// Every scene the tests make, by name (the built-in scenes are found by [`builtin::by_name`]).
const MADE: &[(&str, fn() -> Scene)] = &[
    ("plane-sphere-sun", plane_sphere_sun),
    ("plane-sphere-with-sun", plane_sphere_with_sun),
    ("plane-sphere-three-lights", plane_sphere_three_lights),
    ("plane-sphere-orthographic", plane_sphere_orthographic),
    ("cornell-point", cornell_point),
    ("mesh-on-plane-sun", mesh_on_plane_sun),
    ("mesh-on-plane-flat", mesh_on_plane_flat),
    ("camera-in-shadow", camera_in_shadow),
    ("near-plane-cut", near_plane_cut),
    ("caster-behind-camera", caster_behind_camera),
    ("open-box", open_box),
    ("open-box-sun", open_box_sun),
    ("two-boxes", two_boxes),
    ("planar-receivers", planar_receivers),
    ("light-below-the-top", light_below_the_top),
    ("box-field", box_field),
    ("plane-sphere-disk", plane_sphere_disk),
    ("area-light-two-sided", area_light_two_sided),
    ("plane-sphere-ball", plane_sphere_ball),
];

/// A test scene by name: one of [`MADE`] or a built-in scene.
pub fn by_name(name: &str) -> Option<Scene> {
    match MADE.iter().find(|(n, _)| *n == name) {
        Some((_, make)) => Some(make()),
        None => builtin::by_name(name),
    }
}

/// Whether [`by_name`] knows `name`, without building the scene.
pub fn exists(name: &str) -> bool {
    MADE.iter().any(|(n, _)| *n == name) || builtin::NAMES.contains(&name)
}

/// Every name [`by_name`] knows, for error messages.
pub fn names() -> Vec<&'static str> {
    builtin::NAMES.iter().copied().chain(MADE.iter().map(|(n, _)| *n)).collect()
}

fn builtin(name: &str) -> Scene {
    builtin::by_name(name).unwrap()
}

/// `scene` renamed, its lights replaced by `lights` (named "light 0", "light 1", …).
pub fn with_lights(mut scene: Scene, name: &str, lights: Vec<LightKind>) -> Scene {
    scene.name = name.to_string();
    scene.lights = lights.into_iter().enumerate().map(|(i, kind)| Light { name: format!("light {i}"), kind }).collect();
    scene
}

/// A sun `elevation`° above the horizon, from `azimuth`° (from +X toward +Z), irradiance 3.
pub fn sun(elevation: f32, azimuth: f32) -> LightKind {
    let (e, a) = (elevation.to_radians(), azimuth.to_radians());
    LightKind::Directional { ws_direction: -Vec3::new(e.cos() * a.cos(), e.sin(), e.cos() * a.sin()), irradiance: Vec3::splat(3.0) }
}

/// A point light of intensity 60.
pub fn point(ws_position: Vec3) -> LightKind {
    LightKind::Point { ws_position, intensity: Vec3::splat(60.0) }
}

fn plane_sphere_sun() -> Scene {
    with_lights(builtin("plane-sphere"), "plane-sphere-sun", vec![sun(40.0, -60.0)])
}

/// area-light with its rect light emitting from both faces (its emitter material double-sided),
/// stood up at 1.6 m and tilted 70° from the horizontal, so that each face lights a part of
/// the ground the camera sees, one of them with the sphere's shadow.
fn area_light_two_sided() -> Scene {
    let mut scene = builtin("area-light");
    scene.name = "area-light-two-sided".into();
    let tilt = 70f32.to_radians();
    let shape = penumbra_scene::AreaShape::Rect {
        center: Vec3::new(0.1, 1.6, 0.2),
        u_half: Vec3::X * 0.5,
        v_half: Vec3::new(0.0, tilt.sin(), tilt.cos()) * 0.5,
    };
    let LightKind::Area(area) = &mut scene.lights[0].kind else { panic!("area-light has an area light") };
    area.two_sided = true;
    area.shape = shape;
    let mesh = &mut scene.meshes[area.mesh];
    let (ws_positions, ws_normals, triangles) = shapes::area_light_mesh(&shape);
    (mesh.ws_positions, mesh.ws_normals, mesh.triangles) = (ws_positions, ws_normals, triangles);
    let material = mesh.material;
    scene.materials[material].double_sided = true;
    penumbra_scene::validate::validate(scene).unwrap()
}

/// plane-sphere under a sphere light (radius 1.4 m, its centre 4.4 m up): points all over a ball, half of
/// them facing away from everything.
fn plane_sphere_ball() -> Scene {
    let scene = with_lights(builtin("plane-sphere"), "plane-sphere-ball", vec![]);
    let shape = penumbra_scene::AreaShape::Sphere { center: Vec3::new(2.0, 4.4, 1.2), radius: 1.4 };
    with_area_light(scene, "ball", shape, Vec3::splat(20.0))
}

/// plane-sphere under a large disk light (radius 1.2 m, 6 m up, facing the sphere): wide
/// penumbrae, the large-light case of the soft-shadow tests.
fn plane_sphere_disk() -> Scene {
    let scene = with_lights(builtin("plane-sphere"), "plane-sphere-disk", vec![]);
    let ws_center = Vec3::new(3.0, 6.0, 2.0);
    let shape = penumbra_scene::AreaShape::Disk { center: ws_center, normal: (Vec3::new(0.0, 1.0, 0.0) - ws_center).normalize(), radius: 1.2 };
    with_area_light(scene, "disk", shape, Vec3::splat(25.0))
}

/// `scene` with a one-sided area light of `shape` added: its emitter mesh (black, emitting
/// `radiance`) and the light, as the built-in scenes make them; validated.
fn with_area_light(mut scene: Scene, name: &str, shape: penumbra_scene::AreaShape, radiance: Vec3) -> Scene {
    scene.materials.push(Material { name: name.into(), base_color: Vec3::ZERO, emission: radiance, double_sided: false, ..Default::default() });
    let (ws_positions, ws_normals, triangles) = shapes::area_light_mesh(&shape);
    scene.meshes.push(Geometry { ws_positions, ws_normals, triangles }.into_mesh(name, scene.materials.len() - 1));
    let area = penumbra_scene::AreaLight { shape, radiance, two_sided: false, mesh: scene.meshes.len() - 1 };
    scene.lights.push(Light { name: name.into(), kind: LightKind::Area(area) });
    penumbra_scene::validate::validate(scene).unwrap()
}

/// plane-sphere's point light (a 3 × 2 cube face grid in a shadow atlas) with a sun added.
fn plane_sphere_with_sun() -> Scene {
    let mut scene = builtin("plane-sphere");
    scene.name = "plane-sphere-with-sun".into();
    let ws_direction = Vec3::new(0.4, -1.0, -0.3).normalize();
    scene.lights.push(Light { name: "sun".into(), kind: LightKind::Directional { ws_direction, irradiance: Vec3::splat(2.0) } });
    scene
}

/// plane-sphere under a point light, a low sun and a spot, each with its own S_l.
fn plane_sphere_three_lights() -> Scene {
    let lights = vec![
        point(Vec3::new(3.0, 6.0, 2.0)),
        sun(30.0, 160.0),
        LightKind::Spot {
            ws_position: Vec3::new(-3.0, 5.0, 3.0),
            ws_direction: Vec3::new(3.0, -5.0, -3.0).normalize(),
            intensity: Vec3::splat(80.0),
            inner_cone: 0.3,
            outer_cone: 0.5,
        },
    ];
    with_lights(builtin("plane-sphere"), "plane-sphere-three-lights", lights)
}

/// plane-sphere seen through an orthographic camera from above and in front.
fn plane_sphere_orthographic() -> Scene {
    let mut scene = builtin("plane-sphere");
    scene.name = "plane-sphere-orthographic".into();
    let projection = Projection::Orthographic { xmag: 5.0, ymag: 5.0, znear: 0.1, zfar: 40.0 };
    scene.cameras[0] = Camera::look_at("main", Vec3::new(0.0, 8.0, 9.0), Vec3::new(-0.5, 0.5, 0.0), Vec3::Y, projection);
    scene
}

/// Cornell with its area light replaced by a point light at the light's centre (the emitter
/// quad stays, edge-on to the light, and casts nothing in either renderer).
fn cornell_point() -> Scene {
    let scene = builtin("cornell");
    let LightKind::Area(ref area) = scene.lights[0].kind else { panic!("cornell has an area light") };
    let penumbra_scene::AreaShape::Rect { center, .. } = area.shape else { panic!("a rect light") };
    with_lights(scene.clone(), "cornell-point", vec![LightKind::Point { ws_position: center, intensity: Vec3::splat(0.3) }])
}

fn mesh_on_plane_sun() -> Scene {
    with_lights(builtin("mesh-on-plane"), "mesh-on-plane-sun", vec![sun(35.0, -30.0)])
}

/// mesh-on-plane with the bunny flat-shaded: every triangle has its own three vertices, so
/// only welding makes it a closed mesh again.
fn mesh_on_plane_flat() -> Scene {
    let mut scene = builtin("mesh-on-plane");
    scene.name = "mesh-on-plane-flat".into();
    let bunny = scene.meshes.iter_mut().find(|m| m.name == "bunny").unwrap();
    shapes::flat_shade(bunny);
    scene
}

fn material(scene: &mut Scene, name: &str, base_color: Vec3) -> usize {
    scene.materials.push(Material { name: name.into(), base_color, emission: Vec3::ZERO, double_sided: false, ..Default::default() });
    scene.materials.len() - 1
}

/// A 10 m ground and the given casters (grey), one light, a camera looking from `eye` to `target`.
fn ground_with_casters(name: &str, casters: Vec<(&str, Geometry)>, light: LightKind, eye: Vec3, target: Vec3, znear: f32) -> Scene {
    let mut scene = Scene { name: name.into(), ..Default::default() };
    let ground = material(&mut scene, "ground", Vec3::splat(0.8));
    let grey = material(&mut scene, "caster", Vec3::splat(0.6));
    scene.meshes.push(shapes::plane(Vec3::ZERO, Vec3::Y, 10.0).into_mesh("ground", ground));
    for (mesh, geometry) in casters {
        scene.meshes.push(geometry.into_mesh(mesh, grey));
    }
    scene.lights.push(Light { name: "light".into(), kind: light });
    let projection = Projection::Perspective { yfov: 60f32.to_radians(), aspect: None, znear, zfar: Some(60.0) };
    scene.cameras.push(Camera::look_at("main", eye, target, Vec3::Y, projection));
    penumbra_scene::validate::validate(scene).unwrap()
}

/// A 6 × 6 m roof 3 m up under a point light 8 m up.
fn roof() -> Vec<(&'static str, Geometry)> {
    vec![("roof", shapes::cuboid(Vec3::new(0.0, 3.0, 0.0), Vec3::new(3.0, 0.1, 3.0), Quat::IDENTITY))]
}

/// The eye under the roof, in its shadow, looking out past the shadow's edge.
fn camera_in_shadow() -> Scene {
    ground_with_casters("camera-in-shadow", roof(), point(Vec3::new(0.0, 8.0, 0.0)), Vec3::new(0.0, 1.5, 2.0), Vec3::new(0.0, 0.0, 9.0), 0.1)
}

/// The roof's shadow boundary at eye height runs along z ≈ 3.98; the eye sits just outside it
/// looking along it, so the 0.5 m near plane straddles the boundary.
fn near_plane_cut() -> Scene {
    ground_with_casters("near-plane-cut", roof(), point(Vec3::new(0.0, 8.0, 0.0)), Vec3::new(3.0, 1.5, 4.05), Vec3::new(-3.0, 0.3, 4.05), 0.5)
}

/// A box behind the camera shadows the ground in front of it.
fn caster_behind_camera() -> Scene {
    ground_with_casters(
        "caster-behind-camera",
        vec![("box", shapes::cuboid(Vec3::new(0.0, 2.5, 6.0), Vec3::splat(0.5), Quat::from_rotation_y(0.3)))],
        point(Vec3::new(0.0, 6.0, 12.0)),
        Vec3::new(0.0, 3.0, 4.0),
        Vec3::new(0.0, 0.0, -2.0),
        0.1,
    )
}

/// The open casters' box: 1.5 m on a side, standing on the ground.
const BOX_CENTRE: Vec3 = Vec3::new(0.0, 0.75, 0.0);
/// Where the open casters' camera looks from and to.
const OPEN_EYE: Vec3 = Vec3::new(-1.5, 4.0, 6.0);
const OPEN_TARGET: Vec3 = Vec3::new(-1.5, 0.0, 0.0);

/// The box without its +X face, through which the point light shines into it.
fn open_box() -> Scene {
    let mut open_box = shapes::cuboid(BOX_CENTRE, Vec3::splat(0.75), Quat::IDENTITY);
    open_box.triangles.retain(|t| {
        let mid = t.iter().map(|&i| open_box.ws_positions[i as usize]).sum::<Vec3>() / 3.0 - BOX_CENTRE;
        mid.x < 0.7
    });
    assert_eq!(open_box.triangles.len(), 10);
    ground_with_casters("open-box", vec![("open box", open_box)], point(Vec3::new(5.0, 2.5, 1.0)), OPEN_EYE, OPEN_TARGET, 0.1)
}

/// The closed box under a sun, seen as the open box is.
fn open_box_sun() -> Scene {
    let closed = shapes::cuboid(BOX_CENTRE, Vec3::splat(0.75), Quat::IDENTITY);
    ground_with_casters("open-box-sun", vec![("open box", closed)], sun(30.0, 10.0), OPEN_EYE, OPEN_TARGET, 0.1)
}

/// Two boxes sharing a face, in one mesh: that face's edges have four triangles (non-manifold).
fn two_boxes() -> Scene {
    let a = shapes::cuboid(Vec3::new(-0.5, 0.5, 0.0), Vec3::splat(0.5), Quat::IDENTITY);
    let b = shapes::cuboid(Vec3::new(0.5, 0.5, 0.0), Vec3::splat(0.5), Quat::IDENTITY);
    let base = a.ws_positions.len() as u32;
    let two_boxes = Geometry {
        ws_normals: [a.ws_normals.clone(), b.ws_normals.clone()].concat(),
        ws_positions: [a.ws_positions, b.ws_positions].concat(),
        triangles: a.triangles.iter().copied().chain(b.triangles.iter().map(|t| t.map(|i| i + base))).collect(),
    };
    ground_with_casters("two-boxes", vec![("two boxes", two_boxes)], point(Vec3::new(4.0, 4.0, 1.5)), OPEN_EYE, OPEN_TARGET, 0.1)
}

/// Builds a scene in which every mesh has its own material named after it, seen by a 55°
/// camera (planar_projection's and projective_texture's scenes).
pub struct SceneBuilder(Scene);

impl SceneBuilder {
    pub fn new(name: &str) -> SceneBuilder {
        SceneBuilder(Scene { name: name.to_string(), ..Default::default() })
    }

    pub fn mesh(&mut self, name: &str, geometry: Geometry, albedo: Vec3) -> &mut Self {
        self.0.materials.push(Material { name: name.to_string(), base_color: albedo, emission: Vec3::ZERO, double_sided: false, ..Default::default() });
        self.0.meshes.push(geometry.into_mesh(name, self.0.materials.len() - 1));
        self
    }

    pub fn light(&mut self, name: &str, kind: LightKind) -> &mut Self {
        self.0.lights.push(Light { name: name.to_string(), kind });
        self
    }

    pub fn camera(&mut self, ws_eye: Vec3, ws_target: Vec3) -> Scene {
        let projection = Projection::Perspective { yfov: 55f32.to_radians(), aspect: None, znear: 0.1, zfar: Some(100.0) };
        self.0.cameras.push(Camera::look_at("main", ws_eye, ws_target, Vec3::Y, projection));
        penumbra_scene::validate::validate(std::mem::take(&mut self.0)).unwrap()
    }

    /// A 12 × 12 m ground at y = 0.
    pub fn ground(&mut self) -> &mut Self {
        self.mesh("ground", shapes::plane(Vec3::ZERO, Vec3::Y, 6.0), Vec3::splat(0.8))
    }
}

/// The built-in bunny (1.5 m tall, feet at y = 0), moved to `ws_offset`.
fn bunny(ws_offset: Vec3) -> Geometry {
    let scene = builtin("mesh-on-plane");
    let mesh = scene.meshes.iter().find(|m| m.name == "bunny").unwrap();
    Geometry { ws_positions: mesh.ws_positions.iter().map(|&p| p + ws_offset).collect(), ws_normals: mesh.ws_normals.clone(), triangles: mesh.triangles.clone() }
}

/// A ground plane and two walls with boxes, spheres (one above a box) and the bunny, lit by a
/// directional, a point and a spot light (one S_l each).
fn planar_receivers() -> Scene {
    SceneBuilder::new("planar receivers")
        .ground()
        .mesh("back wall", shapes::quad(Vec3::new(0.0, 2.0, -4.0), Vec3::X * 6.0, Vec3::Y * 2.0), Vec3::splat(0.7))
        .mesh("left wall", shapes::quad(Vec3::new(-5.0, 2.0, 1.0), Vec3::Z * -5.0, Vec3::Y * 2.0), Vec3::splat(0.7))
        .mesh("box", shapes::cuboid(Vec3::new(1.2, 0.6, -0.8), Vec3::splat(0.6), Quat::from_rotation_y(0.4)), Vec3::new(0.3, 0.45, 0.8))
        .mesh("slab", shapes::cuboid(Vec3::new(-2.2, 0.75, 0.8), Vec3::new(0.4, 0.75, 0.9), Quat::from_rotation_y(-0.3)), Vec3::new(0.6, 0.6, 0.5))
        .mesh("ball", shapes::uv_sphere(Vec3::new(0.8, 0.7, 1.8), 0.7, 48, 24), Vec3::new(0.8, 0.35, 0.25))
        .mesh("ball over the box", shapes::uv_sphere(Vec3::new(1.2, 1.75, -0.8), 0.35, 32, 16), Vec3::new(0.8, 0.6, 0.2))
        .mesh("bunny", bunny(Vec3::new(-1.5, 0.0, -2.2)), Vec3::new(0.8, 0.75, 0.7))
        .light("sun", LightKind::Directional { ws_direction: Vec3::new(-1.0, -0.75, -0.25).normalize(), irradiance: Vec3::splat(1.5) })
        .light("point", LightKind::Point { ws_position: Vec3::new(3.5, 3.5, 1.0), intensity: Vec3::splat(30.0) })
        .light(
            "spot",
            LightKind::Spot {
                ws_position: Vec3::new(-1.0, 4.5, 4.0),
                ws_direction: (Vec3::new(-1.5, 0.0, -2.0) - Vec3::new(-1.0, 4.5, 4.0)).normalize(),
                intensity: Vec3::splat(60.0),
                inner_cone: 25f32.to_radians(),
                outer_cone: 40f32.to_radians(),
            },
        )
        .camera(Vec3::new(5.5, 5.0, 6.5), Vec3::new(-1.0, 0.5, -1.0))
}

/// A pillar taller than the point light beside it: its part above the light would project
/// onto the ground on the light's far side, which the camera looks at.
fn light_below_the_top() -> Scene {
    SceneBuilder::new("light below the top")
        .ground()
        .mesh("pillar", shapes::cuboid(Vec3::new(-1.0, 2.0, 0.0), Vec3::new(0.3, 2.0, 0.3), Quat::IDENTITY), Vec3::splat(0.5))
        .light("point", LightKind::Point { ws_position: Vec3::new(0.5, 1.2, 0.0), intensity: Vec3::splat(20.0) })
        .camera(Vec3::new(3.0, 2.5, 0.5), Vec3::new(-1.0, 0.0, 0.0))
}

/// 49 boxes of different heights on the ground under a sun: 295 planar receivers, more than
/// one batch of 8-bit stencil ids.
fn box_field() -> Scene {
    let mut b = SceneBuilder::new("box field");
    b.ground();
    for i in 0..49 {
        let (x, z) = ((i % 7) as f32 - 3.0, (i / 7) as f32 - 3.0);
        let half_height = 0.2 + 0.05 * ((i * 5) % 7) as f32;
        let geometry = shapes::cuboid(Vec3::new(x, half_height, z), Vec3::new(0.3, half_height, 0.3), Quat::from_rotation_y(0.1 * i as f32));
        b.mesh(&format!("box {i}"), geometry, Vec3::splat(0.6));
    }
    b.light("sun", LightKind::Directional { ws_direction: Vec3::new(-1.0, -0.6, -0.4).normalize(), irradiance: Vec3::splat(2.0) })
        .camera(Vec3::new(4.0, 6.0, 6.0), Vec3::new(0.0, 0.0, 0.0))
}
