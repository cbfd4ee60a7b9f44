//! The bodies of penumbra's fuzz targets (one binary each under `src/bin/`, run by
//! `scripts/fuzz.sh` under AFL++). Each takes the fuzzer's bytes and hands them to penumbra as a
//! user would: as a file on disk for the loaders (so that their paths, extensions and sibling
//! files take part), as the text of a command-line flag for the grammars. An `Err` is the
//! expected answer to bad input; a finding is a panic, an abort, a hang (AFL++'s `-t`), or more
//! than 2 GiB held at once ([`alloc_cap`]). The targets use `afl::fuzz_nohook!`: a panic that
//! penumbra contains itself (a third-party image decoder's, `image_file::decode`) is not a
//! finding; one that reaches the harness aborts it all the same.

pub mod alloc_cap;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

#[global_allocator]
static ALLOCATOR: alloc_cap::CappedAllocator = alloc_cap::CappedAllocator;

/// A 2 × 2 RGBA PNG with one transparent texel, present in every target's folder as `t.png`,
/// so that inputs naming a texture file (glTF `uri`, OBJ `map_Kd`/`map_d`) reach the decoder.
const TEXTURE_PNG: &[u8] = include_bytes!("../t.png");

/// This process's scratch folder (made once: AFL++'s persistent mode runs many inputs in one
/// process), holding `t.png`; removed by the OS's temporary-file cleaning, not by us, because
/// AFL++ ends the process with a signal.
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("penumbra-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a scratch folder in the temporary directory");
        std::fs::write(dir.join("t.png"), TEXTURE_PNG).expect("the scratch texture");
        dir
    })
}

/// Writes `bytes` to the scratch file `name` and loads it as penumbra loads a scene file
/// (loader by extension, then validation).
fn load_file(name: &str, bytes: &[u8]) -> Option<penumbra_scene::Scene> {
    let path = scratch().join(name);
    std::fs::write(&path, bytes).expect("the scratch folder is writable");
    penumbra_scene::load(&path).ok()
}

/// A glTF JSON file (`.gltf`); its buffers and images by `data:` URI or as `t.png`.
pub fn gltf_json(bytes: &[u8]) -> Option<penumbra_scene::Scene> {
    load_file("in.gltf", bytes)
}

/// A binary glTF file (`.glb`).
pub fn glb(bytes: &[u8]) -> Option<penumbra_scene::Scene> {
    load_file("in.glb", bytes)
}

/// What separates the OBJ file from its MTL library in an `obj_mtl` input.
pub const MTL_SEPARATOR: &[u8] = b"\n#--- m.mtl ---\n";

/// An OBJ file and, after [`MTL_SEPARATOR`], the material library `m.mtl` beside it (which the
/// OBJ names with `mtllib m.mtl`). Without a separator the input is the OBJ alone and `m.mtl`
/// is absent.
pub fn obj_mtl(bytes: &[u8]) -> Option<penumbra_scene::Scene> {
    let (obj, mtl) = match bytes.windows(MTL_SEPARATOR.len()).position(|w| w == MTL_SEPARATOR) {
        Some(at) => (&bytes[..at], Some(&bytes[at + MTL_SEPARATOR.len()..])),
        None => (bytes, None),
    };
    let mtl_path = scratch().join("m.mtl");
    match mtl {
        Some(mtl) => std::fs::write(&mtl_path, mtl).expect("the scratch folder is writable"),
        None => {
            let _ = std::fs::remove_file(&mtl_path);
        }
    }
    load_file("in.obj", obj)
}

/// A PLY file, ASCII or binary.
pub fn ply(bytes: &[u8]) -> Option<penumbra_scene::Scene> {
    load_file("in.ply", bytes)
}

/// An image file as a texture is read: its kind sniffed from its first bytes (PNG or JPEG), or
/// tried as both when it is neither, under penumbra's caps.
pub fn image(bytes: &[u8]) {
    use penumbra_scene::image_file::{ImageKind, decode};
    let kinds = match ImageKind::sniff(bytes) {
        Some(kind) => vec![kind],
        None => vec![ImageKind::Png, ImageKind::Jpeg],
    };
    for kind in kinds {
        if let Ok(image) = decode(bytes, kind, "the fuzzed image") {
            assert_eq!(image.rgba8.len(), 4 * image.width as usize * image.height as usize, "a decoded image has 4 bytes a texel");
        }
    }
}

/// The `--light`, `--look-from`/`--look-at` and `--fov` grammars: the input's lines are, in
/// turn, a light spec, the eye, the target and the field of view; a look that parses is
/// applied to a built-in scene's camera, as `render` does.
pub fn light_look(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let mut lines = text.lines();
    if let Some(spec) = lines.next() {
        let _ = penumbra_scene::light_spec::parse(spec);
    }
    let (Some(eye), Some(target)) = (lines.next(), lines.next()) else { return };
    let (Ok(ws_eye), Ok(ws_target)) = (penumbra_scene::look::parse_point(eye), penumbra_scene::look::parse_point(target)) else { return };
    let fov_degrees = lines.next().and_then(|f| f.trim().parse::<f32>().ok());
    let look = penumbra_scene::look::Look { ws_eye, ws_target, fov_degrees };
    static SCENE: OnceLock<penumbra_scene::Scene> = OnceLock::new();
    let scene = SCENE.get_or_init(|| penumbra_scene::builtin::by_name("plane-sphere").expect("a built-in scene"));
    if let Ok(camera) = look.apply(&scene.cameras[0], &scene.bounds()) {
        assert!(camera.world_from_camera.is_finite(), "an applied look gives a finite camera");
    }
}

/// The `--set` grammar and every technique's parameters and rules: the first line names a
/// technique (an unknown name takes the registry's error path), or `ao METHOD` an
/// ambient-occlusion method, each further line is one `--set KEY=VALUE` (`ao.KEY=VALUE` for a
/// method, through `--ao`'s own parsing). Parameters that parse are checked against a built-in
/// scene, as `render` does before it opens a device.
pub fn params(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let mut lines = text.lines();
    let Some(name) = lines.next() else { return };
    if let Some(method) = name.trim().strip_prefix("ao ") {
        let Ok(assignments) = lines.map(penumbra::params::split_assignment).collect::<Result<Vec<_>, _>>() else { return };
        // An error is an answer; only a panic is a finding. `--ao`'s parsing: the `ao.` keys
        // split off, checked against the method's parameters and rules.
        let Ok(desc) = penumbra::ambient_occlusion::find(method.trim()) else { return };
        let (_, sets) = penumbra::ambient_occlusion::split_sets(&assignments);
        if let Ok(params) = desc.parse(&sets) {
            let _ = params.describe();
        }
        return;
    }
    let Ok(desc) = penumbra::registry::find(name.trim()) else { return };
    let Ok(assignments) = lines.map(penumbra::params::split_assignment).collect::<Result<Vec<_>, _>>() else { return };
    let Ok(params) = desc.parse(&assignments) else { return };
    static SCENES: OnceLock<Vec<penumbra_scene::Scene>> = OnceLock::new();
    let scenes = SCENES.get_or_init(|| {
        ["foliage", "area-light", "spot-room"].map(|n| penumbra_scene::validate::validate(penumbra_scene::builtin::by_name(n).unwrap()).unwrap()).into()
    });
    for scene in scenes {
        let _ = desc.check(&params, scene);
        let _ = (desc.applies)(name, &params, scene);
    }
}

/// Reads the `setup` target's little scene language from the fuzzer's bytes, so that mutations
/// move vertices and change topology rather than break a file's syntax:
///
/// - byte 0: the lights, one bit each: point, sun, spot, rectangle, disk, sphere, the first mesh
///   as an emitter, and (bit 7) a second point light at the first one's place;
/// - byte 1: the materials, two bits a mesh: opaque, cut-out (a checker texture), translucent
///   (alpha ½), or translucent textured;
/// - then up to 4 meshes: a vertex count and a triangle count (one byte each), the vertices as
///   three signed bytes (a quarter metre a step; -128 is NaN and 127 is 10³⁰, to reach the
///   validation of non-finite input), and the triangles as three vertex indices (bytes, taken as
///   they are, so some fall outside the mesh).
pub fn scene_from_bytes(bytes: &[u8]) -> penumbra_scene::Scene {
    use glam::{Vec2, Vec3};
    use penumbra_scene::*;
    let mut at = 0;
    let mut next = || {
        let b = bytes.get(at).copied();
        at += 1;
        b
    };
    let (lights, materials) = (next().unwrap_or(1), next().unwrap_or(0));
    let checker = Image::new("checker", 2, 2, vec![255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255]);
    let mut scene = Scene { name: "fuzzed".into(), images: vec![checker], ..Default::default() };
    for m in 0..4 {
        let (Some(vertices), Some(triangles)) = (next(), next()) else { break };
        let coordinate = |b: u8| match b as i8 {
            -128 => f32::NAN,
            127 => 1e30,
            v => f32::from(v) * 0.25,
        };
        let ws_positions: Vec<Vec3> = (0..vertices).map_while(|_| Some(Vec3::new(coordinate(next()?), coordinate(next()?), coordinate(next()?)))).collect();
        let triangles: Vec<[u32; 3]> = (0..triangles).map_while(|_| Some([next()?, next()?, next()?].map(u32::from))).collect();
        let mut material = Material::diffuse(&format!("material {m}"), Vec3::splat(0.7));
        material.double_sided = true;
        match (materials >> (2 * m)) & 3 {
            1 => (material.alpha_mode, material.base_color_texture) = (AlphaMode::Mask, Some(TextureRef::new(0, Sampler::default()))),
            2 => (material.alpha_mode, material.alpha) = (AlphaMode::Blend, 0.5),
            3 => (material.alpha_mode, material.base_color_texture) = (AlphaMode::Blend, Some(TextureRef::new(0, Sampler::default()))),
            _ => {}
        }
        let uvs = ws_positions.iter().map(|p| Vec2::new(p.x, p.z)).collect();
        let ws_normals = vec![Vec3::Y; ws_positions.len()];
        scene.materials.push(material);
        scene.meshes.push(Mesh { name: format!("mesh {m}"), ws_positions, ws_normals, uvs: Some(uvs), lightmap_uvs: None, triangles, material: m });
    }
    let add_area = |scene: &mut Scene, shape: AreaShape| {
        let (ws_positions, ws_normals, triangles) = shapes::area_light_mesh(&shape);
        let material = scene.materials.len();
        scene.materials.push(Material { emission: Vec3::splat(5.0), ..Material::diffuse("emitter", Vec3::ZERO) });
        scene.meshes.push(Mesh { name: "emitter".into(), ws_positions, ws_normals, uvs: None, lightmap_uvs: None, triangles, material });
        let area = AreaLight { shape, radiance: Vec3::splat(5.0), two_sided: false, mesh: scene.meshes.len() - 1 };
        scene.lights.push(Light { name: "area".into(), kind: LightKind::Area(area) });
    };
    let (down, above) = (Vec3::NEG_Y, Vec3::new(0.3, 4.0, 0.2));
    let bit = |b: u32| lights & (1 << b) != 0;
    if bit(0) || bit(7) {
        for _ in 0..1 + u32::from(bit(7)) {
            scene.lights.push(Light { name: "point".into(), kind: LightKind::Point { ws_position: above, intensity: Vec3::splat(20.0) } });
        }
    }
    if bit(1) {
        let kind = LightKind::Directional { ws_direction: Vec3::new(0.3, -1.0, 0.2).normalize(), irradiance: Vec3::splat(3.0) };
        scene.lights.push(Light { name: "sun".into(), kind });
    }
    if bit(2) {
        let kind = LightKind::Spot { ws_position: above, ws_direction: down, intensity: Vec3::splat(30.0), inner_cone: 0.2, outer_cone: 0.7 };
        scene.lights.push(Light { name: "spot".into(), kind });
    }
    if bit(3) {
        add_area(&mut scene, AreaShape::Rect { center: above, u_half: Vec3::X * 0.5, v_half: Vec3::Z * 0.5 });
    }
    if bit(4) {
        add_area(&mut scene, AreaShape::Disk { center: above, normal: down, radius: 0.4 });
    }
    if bit(5) {
        add_area(&mut scene, AreaShape::Sphere { center: above, radius: 0.3 });
    }
    if bit(6) && !scene.meshes.is_empty() {
        scene.materials[0].emission = Vec3::splat(2.0);
        let area = AreaLight { shape: AreaShape::Mesh, radiance: Vec3::splat(2.0), two_sided: true, mesh: 0 };
        scene.lights.push(Light { name: "mesh emitter".into(), kind: LightKind::Area(area) });
    }
    scene
}

/// Scene validation handed on to every technique's CPU-side setup
/// (`penumbra::cpu_stages`: adjacency and volumes, receivers, the BVH and traced pixels, exact
/// shadow polygons, light-map charts, radiosity meshing, emitter points): a scene made from the
/// bytes by [`scene_from_bytes`] that validates runs every stage.
pub fn setup(bytes: &[u8]) {
    if let Ok(scene) = penumbra_scene::validate::validate(scene_from_bytes(bytes)) {
        let outcomes = penumbra::cpu_stages::run(&scene);
        // When replaying an input by hand: what each stage made and what it cost.
        if std::env::var_os("PENUMBRA_FUZZ_VERBOSE").is_some() {
            for o in outcomes {
                eprintln!("{:>18}: {:>9.2} ms  {:?}", o.stage, o.ms, o.result.map_err(|e| e.to_string()));
            }
        }
    }
}
