//! Every built-in scene survives export to .glb and loading back, up to f32 rounding.

mod common;

use glam::{Affine2, Mat4, Vec2, Vec3};
use penumbra_scene::gltf_export::{export_glb, write_glb};
use penumbra_scene::validate::validate;
use penumbra_scene::{AlphaMode, AreaLight, AreaShape, Camera, Filter, Image, Light, LightKind, Material, Mesh, Projection, Sampler, Scene, TextureRef, Wrap, builtin};
use serde_json::Value;

const RELATIVE: f32 = 1e-5;

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= RELATIVE * a.abs().max(b.abs()).max(1.0)
}

fn close3(a: Vec3, b: Vec3) -> bool {
    (0..3).all(|k| close(a[k], b[k]))
}

fn assert_meshes(name: &str, a: &Mesh, b: &Mesh) {
    let what = format!("{name}: mesh '{}'", a.name);
    assert_eq!((a.name.as_str(), a.material), (b.name.as_str(), b.material), "{what}");
    assert_eq!(a.triangles, b.triangles, "{what}: triangles");
    assert_eq!(a.ws_positions.len(), b.ws_positions.len(), "{what}: vertex count");
    assert!(a.ws_positions.iter().zip(&b.ws_positions).all(|(p, q)| close3(*p, *q)), "{what}: positions");
    assert!(a.ws_normals.iter().zip(&b.ws_normals).all(|(n, m)| close3(*n, *m)), "{what}: normals");
    assert_eq!(a.uvs, b.uvs, "{what}: uvs");
    assert_eq!(a.lightmap_uvs, b.lightmap_uvs, "{what}: light-map uvs (TEXCOORD_1)");
}

fn assert_materials(name: &str, a: &Material, b: &Material) {
    let what = format!("{name}: material '{}'", a.name);
    assert_eq!((a.name.as_str(), a.double_sided), (b.name.as_str(), b.double_sided), "{what}");
    assert!(close3(a.base_color, b.base_color), "{what}: base color {} vs {}", a.base_color, b.base_color);
    assert!(close3(a.emission, b.emission), "{what}: emission {} vs {}", a.emission, b.emission);
    assert_eq!((a.alpha, a.alpha_mode, a.alpha_cutoff), (b.alpha, b.alpha_mode, b.alpha_cutoff), "{what}: alpha");
    match (&a.base_color_texture, &b.base_color_texture) {
        (Some(t), Some(u)) => {
            assert_eq!((t.image, t.sampler, t.tex_coord), (u.image, u.sampler, u.tex_coord), "{what}: texture");
            // A rotation goes through its angle: equal up to f32 rounding, else exactly.
            assert!(t.transform.abs_diff_eq(u.transform, 1e-6), "{what}: texture transform {:?} vs {:?}", t.transform, u.transform);
        }
        (t, u) => assert_eq!(t, u, "{what}: texture"),
    }
}

fn assert_lights(name: &str, a: &Light, b: &Light) {
    let what = format!("{name}: light '{}'", a.name);
    assert_eq!(a.name, b.name, "{what}");
    let ok = match (&a.kind, &b.kind) {
        (
            LightKind::Directional { ws_direction: d0, irradiance: e0 },
            LightKind::Directional { ws_direction: d1, irradiance: e1 },
        ) => close3(*d0, *d1) && close3(*e0, *e1),
        (LightKind::Point { ws_position: p0, intensity: i0 }, LightKind::Point { ws_position: p1, intensity: i1 }) => {
            close3(*p0, *p1) && close3(*i0, *i1)
        }
        (
            LightKind::Spot { ws_position: p0, ws_direction: d0, intensity: i0, inner_cone: a0, outer_cone: b0 },
            LightKind::Spot { ws_position: p1, ws_direction: d1, intensity: i1, inner_cone: a1, outer_cone: b1 },
        ) => close3(*p0, *p1) && close3(*d0, *d1) && close3(*i0, *i1) && close(*a0, *a1) && close(*b0, *b1),
        (LightKind::Area(l0), LightKind::Area(l1)) => {
            let shapes = match (l0.shape, l1.shape) {
                (
                    AreaShape::Rect { center: c0, u_half: u0, v_half: v0 },
                    AreaShape::Rect { center: c1, u_half: u1, v_half: v1 },
                ) => close3(c0, c1) && close3(u0, u1) && close3(v0, v1),
                (s0, s1) => s0 == s1,
            };
            shapes && close3(l0.radiance, l1.radiance) && l0.two_sided == l1.two_sided && l0.mesh == l1.mesh
        }
        _ => false,
    };
    assert!(ok, "{what}: {:?} vs {:?}", a.kind, b.kind);
}

fn assert_cameras(name: &str, a: &Camera, b: &Camera) {
    let what = format!("{name}: camera '{}'", a.name);
    assert_eq!(a.name, b.name, "{what}");
    let (m0, m1) = (a.world_from_camera.to_cols_array(), b.world_from_camera.to_cols_array());
    assert!(
        m0.iter().zip(&m1).all(|(x, y)| close(*x, *y)),
        "{what}: transform {:?} vs {:?}",
        a.world_from_camera,
        b.world_from_camera
    );
    let ok = match (a.projection, b.projection) {
        (
            Projection::Perspective { yfov: f0, aspect: a0, znear: n0, zfar: z0 },
            Projection::Perspective { yfov: f1, aspect: a1, znear: n1, zfar: z1 },
        ) => {
            close(f0, f1)
                && a0 == a1
                && close(n0, n1)
                && z0.zip(z1).is_none_or(|(x, y)| close(x, y))
                && z0.is_some() == z1.is_some()
        }
        (p0, p1) => p0 == p1,
    };
    assert!(ok, "{what}: {:?} vs {:?}", a.projection, b.projection);
}

fn assert_same_scene(name: &str, a: &Scene, b: &Scene) {
    assert_eq!(a.name, b.name);
    assert!(close3(a.ambient, b.ambient), "{name}: ambient");
    assert_eq!(a.meshes.len(), b.meshes.len(), "{name}: mesh count");
    assert_eq!(a.materials.len(), b.materials.len(), "{name}: material count");
    assert_eq!(a.lights.len(), b.lights.len(), "{name}: light count");
    assert_eq!(a.cameras.len(), b.cameras.len(), "{name}: camera count");
    // Byte for byte, names and sizes too.
    assert_eq!(a.images, b.images, "{name}: images");
    a.meshes.iter().zip(&b.meshes).for_each(|(x, y)| assert_meshes(name, x, y));
    a.materials.iter().zip(&b.materials).for_each(|(x, y)| assert_materials(name, x, y));
    a.lights.iter().zip(&b.lights).for_each(|(x, y)| assert_lights(name, x, y));
    a.cameras.iter().zip(&b.cameras).for_each(|(x, y)| assert_cameras(name, x, y));
}

/// The JSON chunk of a .glb.
fn glb_json(glb: &[u8]) -> Value {
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    assert_eq!(&glb[16..20], b"JSON");
    serde_json::from_slice(&glb[20..20 + len]).unwrap()
}

#[test]
fn every_builtin_scene_round_trips_through_glb() {
    let dir = common::temp_dir("round_trip");
    for &name in builtin::NAMES {
        let original = validate(builtin::by_name(name).unwrap()).unwrap();
        let path = dir.join(format!("{name}.glb"));
        write_glb(&original, &path).unwrap();
        let loaded = penumbra_scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_same_scene(name, &original, &loaded);
    }
}

#[test]
fn ambient_and_every_light_kind_round_trip() {
    let mut scene = validate(builtin::by_name("plane-sphere").unwrap()).unwrap();
    scene.name = "all lights".into();
    scene.ambient = Vec3::new(0.01, 0.02, 0.03);
    // An area light between punctual ones: the loaded order must be the original one, since
    // AOV channel lightN means scene.lights[N].
    let shape = AreaShape::Disk { center: Vec3::new(0.0, 3.0, 0.0), normal: -Vec3::Y, radius: 0.3 };
    let (ws_positions, ws_normals, triangles) = penumbra_scene::shapes::area_light_mesh(&shape);
    scene.materials.push(Material { name: "disk emitter".into(), base_color: Vec3::ZERO, emission: Vec3::splat(7.0), double_sided: false, ..Default::default() });
    let material = scene.materials.len() - 1;
    // With light-map coordinates, which must come back as TEXCOORD_1.
    let lightmap_uvs = Some(ws_positions.iter().map(|p| glam::Vec2::new(0.5 + p.x, 0.5 + p.z)).collect());
    scene.meshes.push(Mesh { name: "disk".into(), ws_positions, ws_normals, uvs: None, lightmap_uvs, triangles, material });
    let area = AreaLight { shape, radiance: Vec3::splat(7.0), two_sided: false, mesh: scene.meshes.len() - 1 };
    scene.lights.push(Light { name: "disk".into(), kind: LightKind::Area(area) });
    scene.lights.push(Light {
        name: "sun".into(),
        kind: LightKind::Directional {
            ws_direction: Vec3::new(0.3, -0.9, 0.1).normalize(),
            irradiance: Vec3::new(3.0, 2.0, 1.0),
        },
    });
    scene.lights.push(Light {
        name: "spot".into(),
        kind: LightKind::Spot {
            ws_position: Vec3::new(1.0, 4.0, -2.0),
            ws_direction: Vec3::new(0.0, 0.0, 1.0),
            intensity: Vec3::new(0.0, 5.0, 50.0),
            inner_cone: 0.2,
            outer_cone: 0.6,
        },
    });
    // Straight down is the antiparallel case of rotating -Z onto the direction.
    scene.lights.push(Light {
        name: "black".into(),
        kind: LightKind::Spot {
            ws_position: Vec3::Y,
            ws_direction: -Vec3::Y,
            intensity: Vec3::ZERO,
            inner_cone: 0.0,
            outer_cone: 0.5,
        },
    });
    scene.cameras.push(Camera {
        name: "ortho".into(),
        world_from_camera: Mat4::look_at_rh(Vec3::new(5.0, 5.0, 5.0), Vec3::ZERO, Vec3::Y).inverse(),
        projection: Projection::Orthographic { xmag: 4.0, ymag: 3.0, znear: 0.5, zfar: 50.0 },
    });
    let dir = common::temp_dir("all_lights");
    let path = dir.join("all.glb");
    write_glb(&scene, &path).unwrap();
    assert_same_scene("all lights", &scene, &penumbra_scene::load(&path).unwrap());
}

#[test]
fn an_empty_scene_exports_but_does_not_load() {
    // Exporting is total; loading refuses a scene with nothing to render rather than
    // producing a black image that looks like a result.
    let scene = Scene { name: "empty".into(), ambient: Vec3::splat(0.1), ..Default::default() };
    let glb = export_glb(&scene);
    let json = glb_json(&glb);
    assert!(json.get("meshes").is_none() && json.get("nodes").is_none(), "{json}");
    let path = common::temp_dir("empty").join("empty.glb");
    std::fs::write(&path, glb).unwrap();
    let message = penumbra_scene::load(&path).unwrap_err().to_string();
    assert!(message.contains("no meshes"), "{message}");
}

#[test]
fn export_declares_extensions_and_position_bounds() {
    let scene = validate(builtin::by_name("area-light").unwrap()).unwrap();
    let json = glb_json(&export_glb(&scene));
    // Radiance 20 exceeds 1, so the emitter needs the strength extension; no punctual lights.
    assert_eq!(json["extensionsUsed"], serde_json::json!(["KHR_materials_emissive_strength"]));
    let light_material = &json["materials"][scene.meshes[scene.meshes.len() - 1].material];
    assert_eq!(light_material["emissiveFactor"], serde_json::json!([1.0, 1.0, 1.0]));
    assert_eq!(light_material["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"], 20.0);
    let ground = &scene.meshes[0];
    let position =
        &json["accessors"][json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].as_u64().unwrap() as usize];
    let max: Vec<f32> = position["max"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32).collect();
    let expected = ground.ws_positions.iter().fold(Vec3::NEG_INFINITY, |m, &p| m.max(p));
    assert_eq!(max, expected.to_array());
    let extras = &json["nodes"][scene.meshes.len() - 1]["extras"]["penumbra_area_light"];
    assert_eq!(extras["shape"], "rect");

    let lit = validate(builtin::by_name("spot-room").unwrap()).unwrap();
    let json = glb_json(&export_glb(&lit));
    assert_eq!(json["extensionsUsed"], serde_json::json!(["KHR_lights_punctual"]));
    assert_eq!(json["extensions"]["KHR_lights_punctual"]["lights"][0]["type"], "spot");
}

#[test]
fn textures_samplers_transforms_and_alpha_modes_round_trip() {
    let mut scene = validate(builtin::by_name("plane-sphere").unwrap()).unwrap();
    scene.name = "textured".into();
    let texels: Vec<u8> = (0..4 * 12).map(|i| (i * 53 % 256) as u8).collect();
    scene.images.push(Image::new("translucent", 4, 3, texels));
    // Every alpha 255 (as a JPEG's): written as an RGB PNG, read back as the same RGBA.
    scene.images.push(Image::new("opaque", 1, 2, vec![9, 8, 7, 255, 1, 2, 3, 255]));
    let nearest = Sampler { mag_filter: Filter::Nearest, min_filter: Filter::Nearest, mipmap_filter: None, wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::MirroredRepeat };
    let mipmapped = Sampler { mag_filter: Filter::Linear, min_filter: Filter::Nearest, mipmap_filter: Some(Filter::Nearest), ..Sampler::default() };
    let transforms = [
        Affine2::IDENTITY,
        Affine2::from_scale_angle_translation(Vec2::new(4.0, 2.0), 0.0, Vec2::new(0.5, -0.25)),
        Affine2::from_scale_angle_translation(Vec2::new(-1.0, 3.0), 0.7, Vec2::new(0.1, 0.2)),
    ];
    let texture = |image, sampler, tex_coord, transform| Some(TextureRef { image, sampler, tex_coord, transform });
    let base = |name: &str| Material::diffuse(name, Vec3::splat(0.7));
    scene.materials = vec![
        Material { alpha_mode: AlphaMode::Mask, alpha_cutoff: 0.3, base_color_texture: texture(0, nearest, 0, transforms[0]), ..base("cut") },
        Material { alpha_mode: AlphaMode::Blend, alpha: 0.4, double_sided: true, base_color_texture: texture(0, mipmapped, 0, transforms[1]), ..base("glass") },
        Material { base_color_texture: texture(1, Sampler::default(), 1, transforms[2]), ..base("painted") },
        // The first's image and sampler again: one glTF texture for both.
        Material { alpha_mode: AlphaMode::Mask, alpha_cutoff: 0.75, alpha: 0.9, base_color_texture: texture(0, nearest, 0, transforms[0]), ..base("cut again") },
    ];
    let copy = scene.meshes[2].clone();
    scene.meshes.push(Mesh { name: "box again".into(), ..copy });
    for (i, mesh) in scene.meshes.iter_mut().enumerate() {
        mesh.material = i;
        mesh.uvs = Some(mesh.ws_positions.iter().map(|p| Vec2::new(p.x, p.z)).collect());
        mesh.lightmap_uvs = Some(mesh.ws_positions.iter().map(|p| Vec2::new(p.y, 0.5)).collect());
    }
    let scene = validate(scene).unwrap();
    let glb = export_glb(&scene);
    let json = glb_json(&glb);
    assert!(json["extensionsUsed"].as_array().unwrap().contains(&serde_json::json!("KHR_texture_transform")), "{}", json["extensionsUsed"]);
    assert!(json["images"].as_array().unwrap().iter().all(|i| i["mimeType"] == "image/png" && i["bufferView"].is_u64()));
    assert_eq!(json["samplers"].as_array().unwrap().len(), 3);
    assert_eq!(json["textures"].as_array().unwrap().len(), 3);
    let path = common::temp_dir("textures_round_trip").join("textured.glb");
    std::fs::write(&path, glb).unwrap();
    let loaded = penumbra_scene::load(&path).unwrap();
    assert_same_scene("textured", &scene, &loaded);
}
