//! OBJ (+MTL) and PLY fixtures written by the tests.

mod common;

use common::parse_message;
use glam::Vec3;
use penumbra_scene::shapes::face_normal;
use penumbra_scene::{AreaShape, LightKind, Scene};

fn write(dir: &std::path::Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

const MTL: &str = "\
newmtl wall
Kd 0.5 0.25 0.125
newmtl lamp
Kd 0 0 0
Ke 12 10 8
";

/// A unit quad on the floor (one polygon, wound to face +Y) and a small emissive triangle.
const OBJ: &str = "\
mtllib room.mtl
o floor
v 0 0 0
v 0 0 1
v 1 0 1
v 1 0 0
usemtl wall
f 1 2 3 4
o lamp
v 0 2 0
v 0 2 1
v 1 2 0
usemtl lamp
f 5 7 6
";

#[test]
fn obj_with_mtl_gives_materials_triangles_and_an_emissive_area_light() {
    let dir = common::temp_dir("obj");
    write(&dir, "room.mtl", MTL.as_bytes());
    let scene = penumbra_scene::load(&write(&dir, "room.obj", OBJ.as_bytes())).unwrap();
    assert_eq!(scene.meshes.iter().map(|m| m.name.as_str()).collect::<Vec<_>>(), ["floor", "lamp"]);
    let floor = &scene.meshes[0];
    assert_eq!(floor.triangles.len(), 2, "the quad is triangulated");
    for t in &floor.triangles {
        let [a, b, c] = t.map(|i| floor.ws_positions[i as usize]);
        assert!(face_normal(a, b, c).normalize().dot(Vec3::Y) > 0.999);
        // No vn lines: flat normals.
        assert!(t.iter().all(|&i| floor.ws_normals[i as usize] == Vec3::Y));
    }
    assert_eq!(scene.materials[floor.material].base_color, Vec3::new(0.5, 0.25, 0.125));
    let lamp_material = &scene.materials[scene.meshes[1].material];
    assert_eq!(lamp_material.emission, Vec3::new(12.0, 10.0, 8.0));
    assert_eq!(scene.lights.len(), 1);
    let LightKind::Area(area) = &scene.lights[0].kind else { panic!("the lamp must be an area light") };
    assert_eq!((area.shape, area.radiance, area.mesh), (AreaShape::Mesh, Vec3::new(12.0, 10.0, 8.0), 1));
}

#[test]
fn obj_without_its_mtl_uses_grey_and_bad_faces_are_errors() {
    let dir = common::temp_dir("obj_bad");
    let scene = penumbra_scene::load(&write(&dir, "lonely.obj", OBJ.as_bytes())).unwrap();
    assert!(scene.meshes.iter().all(|m| scene.materials[m.material].base_color == Vec3::splat(0.8)));
    assert!(scene.lights.is_empty());
    let out_of_range =
        parse_message(penumbra_scene::load(&write(&dir, "range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")));
    assert!(out_of_range.contains("malformed OBJ"), "{out_of_range}");
    let garbage = parse_message(penumbra_scene::load(&write(&dir, "garbage.obj", b"v 0 zero 0\nf 1 2 3\n")));
    assert!(garbage.contains("malformed OBJ"), "{garbage}");
    // The NaN is in the file's vertex 5 (line 6); tobj's re-indexing does not change the number.
    let obj = b"# five vertices\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 nan 0\nf 1 2 3\nf 3 4 5\n";
    let nan = parse_message(penumbra_scene::load(&write(&dir, "nan.obj", obj)));
    assert!(nan.contains("vertex 5 (line 6) has a non-finite position (2, nan, 0)"), "{nan}");
    // Found by the `obj_mtl` fuzz target: tobj wrapped these indices round and panicked.
    let before_any = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3/-2 -2 -1\nvt 0 0\n";
    let before_any = parse_message(penumbra_scene::load(&write(&dir, "relative.obj", before_any)));
    assert!(before_any.contains("line 4: the texture coordinate index -2 is out of range for the 0 texture coordinates read so far."), "{before_any}");
    let beyond = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/9223372036854775807 2/1 3/1\n";
    let beyond = parse_message(penumbra_scene::load(&write(&dir, "beyond.obj", beyond)));
    assert!(beyond.contains("line 5: the texture coordinate index 9223372036854775807 is out of range for the 1 texture coordinates in the file."), "{beyond}");
}

/// Found by the `obj_mtl` fuzz target: a colour with fewer than three values (`Kd 0.`) made
/// tobj panic; the library is now malformed like any other, and its faces grey.
#[test]
fn an_mtl_colour_short_of_three_values_is_a_malformed_library() {
    let dir = common::temp_dir("mtl_short_colour");
    write(&dir, "room.mtl", b"newmtl wall\nKd 0.\n 0.7 0\nnewmtl lamp\nKe 1 2\n");
    let scene = penumbra_scene::load(&write(&dir, "room.obj", OBJ.as_bytes())).unwrap();
    assert!(scene.meshes.iter().all(|m| scene.materials[m.material].base_color == Vec3::splat(0.8)));
    assert!(scene.lights.is_empty());
}

#[test]
fn an_obj_with_a_byte_order_mark_loads() {
    let dir = common::temp_dir("obj_bom");
    let bytes = [b"\xef\xbb\xbf".as_slice(), OBJ.as_bytes()].concat();
    let scene = penumbra_scene::load(&write(&dir, "bom.obj", &bytes)).unwrap();
    assert!(!scene.meshes.is_empty());
}

#[test]
fn a_material_library_outside_the_folder_is_refused_unless_allowed() {
    let dir = common::temp_dir("obj_mtl_outside");
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    write(&dir, "shared.mtl", b"newmtl red\nKd 1 0 0\n");
    let path = write(&dir.join("scene"), "t.obj", b"mtllib ../shared.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n");
    let message = parse_message(penumbra_scene::load(&path));
    assert!(message.contains("material library '../shared.mtl' climbs out") && message.contains("--allow-outside-paths"), "{message}");
    let scene = penumbra_scene::load_with(&path, &penumbra_scene::LoadOptions { allow_outside_paths: true }).unwrap();
    assert_eq!(scene.materials[scene.meshes[0].material].base_color, Vec3::new(1.0, 0.0, 0.0));
}

/// A textured quad facing +Y drawn once per material name, after `mtllib mtl`.
fn textured_obj(mtl: &str, materials: &[&str]) -> String {
    let mut obj = format!("mtllib {mtl}\nv 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n");
    for (i, name) in materials.iter().enumerate() {
        obj += &format!("o quad {i}\nusemtl {name}\nf 1/1 2/2 3/3 4/4\n");
    }
    obj
}

const TEXELS: [u8; 16] = [255, 0, 0, 255, 0, 255, 0, 170, 0, 0, 255, 85, 10, 20, 30, 0];

#[test]
fn mtl_maps_and_dissolve_give_textures_cut_outs_and_translucency() {
    use image::ExtendedColorType as Color;
    use penumbra_scene::{AlphaMode, Sampler};
    let dir = common::temp_dir("obj_maps");
    std::fs::create_dir_all(dir.join("mats/tex")).unwrap();
    std::fs::create_dir_all(dir.join("mats/textures")).unwrap();
    write(&dir, "mats/tex/leaf.png", &common::png(2, 2, Color::Rgba8, &TEXELS));
    write(&dir, "mats/tex/mask.png", &common::png(2, 2, Color::L8, &[0, 255, 128, 10]));
    write(&dir, "mats/tex/small.png", &common::png(1, 1, Color::La8, &[50, 200]));
    write(&dir, "mats/textures/paint.jpg", &common::jpeg(2, 2, &[40, 80, 160].repeat(4)));
    write(&dir, "mats/bark.tga", b"\0\0\x02\0 not decoded");
    let mtl = "\
newmtl leaf\nKd 1 1 1\nmap_Kd tex/leaf.png\nmap_d tex/mask.png
newmtl leaf again\nmap_Kd tex/leaf.png\nmap_d tex/mask.png
newmtl mask only\nKd 0.5 0.5 0.5\nmap_d -imfchan m tex/small.png
newmtl mixed\nmap_Kd tex/leaf.png\nmap_d tex/small.png
newmtl glass\nKd 0.5 0.5 1\nd 0.25
newmtl tinted\nTr 0.75
newmtl painted\nmap_Kd textures\\paint.jpg
newmtl lost\nKd 0.3 0.3 0.3\nmap_Kd nowhere.png
newmtl targa\nmap_Kd bark.tga
";
    write(&dir, "mats/m.mtl", mtl.as_bytes());
    let names = ["leaf", "leaf again", "mask only", "mixed", "glass", "tinted", "painted", "lost", "targa"];
    let scene = penumbra_scene::load(&write(&dir, "t.obj", textured_obj("mats/m.mtl", &names).as_bytes())).unwrap();
    let material = |name: &str| scene.materials.iter().find(|m| m.name == name).unwrap();
    let image = |name: &str| &scene.images[material(name).base_color_texture.as_ref().unwrap().image];

    let leaf = material("leaf");
    assert_eq!((leaf.alpha_mode, leaf.alpha_cutoff, leaf.alpha, leaf.double_sided), (AlphaMode::Mask, 0.5, 1.0, true));
    let texture = leaf.base_color_texture.as_ref().unwrap();
    assert_eq!((texture.sampler, texture.tex_coord), (Sampler::default(), 0));
    // map_Kd's colour, map_d's grey as the alpha.
    let alphas: Vec<u8> = image("leaf").rgba8.chunks(4).map(|t| t[3]).collect();
    assert_eq!(alphas, [0, 255, 128, 10]);
    assert!(image("leaf").rgba8.chunks(4).zip(TEXELS.chunks(4)).all(|(a, b)| a[..3] == b[..3]));
    assert_eq!(material("leaf again").base_color_texture, leaf.base_color_texture, "the same maps, one image");
    // A map_d alone: white texels with its alpha channel (it has one), the factor's colour.
    assert_eq!((&image("mask only").rgba8[..], material("mask only").alpha_mode), (&[255, 255, 255, 200][..], AlphaMode::Mask));
    // A 1 × 1 map_d resampled to the 2 × 2 map_Kd.
    assert!(image("mixed").rgba8.chunks(4).all(|t| t[3] == 200));
    for name in ["glass", "tinted"] {
        let m = material(name);
        assert_eq!((m.alpha_mode, m.alpha, m.double_sided, m.base_color_texture.is_none()), (AlphaMode::Blend, 0.25, true, true), "{name}");
    }
    let painted = image("painted");
    assert!(painted.rgba8.chunks(4).all(|t| t[0].abs_diff(40) <= 3 && t[2].abs_diff(160) <= 3 && t[3] == 255), "{:?}", painted.rgba8);
    assert_eq!(material("painted").alpha_mode, AlphaMode::Opaque);
    // A missing map and one of a format penumbra does not decode: the factors alone.
    assert!(material("lost").base_color_texture.is_none() && material("lost").base_color == Vec3::splat(0.3));
    assert!(material("targa").base_color_texture.is_none());
    assert_eq!(scene.images.len(), 4, "leaf, mask only, mixed, painted");
    // OBJ's v points up the image: vt (0, 0) is the bottom-left texel.
    let quad = scene.meshes.iter().find(|m| m.material == scene.materials.iter().position(|m| m.name == "painted").unwrap()).unwrap();
    assert_eq!(quad.uvs.as_ref().unwrap()[0], glam::Vec2::new(0.0, 1.0));
}

#[test]
fn hostile_obj_maps_are_errors_naming_the_map() {
    let dir = common::temp_dir("obj_maps_bad");
    let scene_dir = dir.join("scene");
    std::fs::create_dir_all(&scene_dir).unwrap();
    let png = common::png(1, 1, image::ExtendedColorType::Rgba8, &[1, 2, 3, 4]);
    write(&dir, "secret.png", &png);
    write(&scene_dir, "huge.png", &common::png_declaring(100_000, 100_000));
    write(&scene_dir, "cut.png", &png[..png.len() - 20]);
    let load = |map: &str, options: &penumbra_scene::LoadOptions| {
        write(&scene_dir, "m.mtl", format!("newmtl x\nmap_Kd {map}\n").as_bytes());
        penumbra_scene::load_with(&write(&scene_dir, "t.obj", textured_obj("m.mtl", &["x"]).as_bytes()), options)
    };
    let strict = penumbra_scene::LoadOptions::default();
    let outside = parse_message(load("../secret.png", &strict));
    assert!(outside.contains("material 'x': its map_Kd '../secret.png' climbs out") && outside.contains("--allow-outside-paths"), "{outside}");
    let allowed = load("../secret.png", &penumbra_scene::LoadOptions { allow_outside_paths: true }).unwrap();
    assert_eq!(&allowed.images[0].rgba8[..], &[1, 2, 3, 4]);
    let huge = parse_message(load("huge.png", &strict));
    assert!(huge.contains("material 'x': its map_Kd 'huge.png'") && huge.contains("cap of 16384"), "{huge}");
    let cut = parse_message(load("cut.png", &strict));
    assert!(cut.contains("material 'x': its map_Kd 'cut.png'") && cut.contains("PNG"), "{cut}");
}

#[test]
fn a_nan_ply_vertex_is_named_by_its_index_and_value() {
    // Binary: ASCII PLY readers refuse "nan" themselves.
    let dir = common::temp_dir("ply_nan");
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                  element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let mut bytes = header.as_bytes().to_vec();
    for v in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, f32::NAN, 0.0f32]] {
        v.iter().for_each(|x| bytes.extend(x.to_le_bytes()));
    }
    bytes.push(3);
    [0i32, 1, 2].iter().for_each(|i| bytes.extend(i.to_le_bytes()));
    let message = parse_message(penumbra_scene::load(&write(&dir, "nan.ply", &bytes)));
    assert!(message.contains("vertex 2 has a non-finite position (0, NaN, 0)"), "{message}");
}

/// A unit square in z = 0 as one quad face, with +Z normals.
const PLY_VERTICES: [[f32; 6]; 4] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    [1.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
];

fn ply_header(format: &str, index_list: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar {index_list}\nend_header\n"
    )
}

fn binary_ply(big_endian: bool) -> Vec<u8> {
    let format = if big_endian { "binary_big_endian" } else { "binary_little_endian" };
    let mut bytes = ply_header(format, "int vertex_indices").into_bytes();
    for value in PLY_VERTICES.iter().flatten() {
        bytes.extend(if big_endian { value.to_be_bytes() } else { value.to_le_bytes() });
    }
    bytes.push(4);
    for index in 0..4i32 {
        bytes.extend(if big_endian { index.to_be_bytes() } else { index.to_le_bytes() });
    }
    bytes
}

fn assert_square(scene: &Scene) {
    let mesh = &scene.meshes[0];
    assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]], "fan triangulation");
    assert_eq!(mesh.ws_positions[2], Vec3::new(1.0, 1.0, 0.0));
    assert!(mesh.ws_normals.iter().all(|&n| n == Vec3::Z));
    assert_eq!(scene.materials[mesh.material].base_color, Vec3::splat(0.8));
}

#[test]
fn ply_ascii_and_binary_of_both_endiannesses_agree() {
    let dir = common::temp_dir("ply");
    let mut ascii = ply_header("ascii", "uint vertex_index");
    for v in PLY_VERTICES {
        ascii += &format!("{} {} {} {} {} {}\n", v[0], v[1], v[2], v[3], v[4], v[5]);
    }
    ascii += "4 0 1 2 3\n";
    let from_ascii = penumbra_scene::load(&write(&dir, "square.ply", ascii.as_bytes())).unwrap();
    assert_square(&from_ascii);
    for big_endian in [false, true] {
        let scene = penumbra_scene::load(&write(&dir, "square.ply", &binary_ply(big_endian))).unwrap();
        assert_square(&scene);
        assert_eq!(scene.meshes, from_ascii.meshes, "big endian: {big_endian}");
    }
}

#[test]
fn ply_without_normals_gets_flat_normals() {
    let dir = common::temp_dir("ply_flat");
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
               element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n0 0 1\n1 0 0\n3 0 1 2\n";
    let mesh = &penumbra_scene::load(&write(&dir, "tri.ply", ply.as_bytes())).unwrap().meshes[0];
    assert!(mesh.ws_normals.iter().all(|&n| n == Vec3::Y), "{:?}", mesh.ws_normals);
}

#[test]
fn malformed_ply_files_are_parse_errors() {
    let dir = common::temp_dir("ply_bad");
    let truncated = binary_ply(false);
    let mut bad_index = binary_ply(false);
    let last = bad_index.len() - 4;
    bad_index[last..].copy_from_slice(&9i32.to_le_bytes());
    let mut negative_index = binary_ply(false);
    negative_index[last..].copy_from_slice(&(-1i32).to_le_bytes());
    let no_faces = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    let no_z = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0\n";
    let empty_faces = "ply\nformat binary_big_endian 1.0\nelement vertex 0\nproperty float x\nelement face 66666660\nend_header\n\x01\x01\x01\x01\x01".to_string();
    let faces_beyond = "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n".to_string();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", truncated[..truncated.len() - 6].to_vec(), "malformed PLY"),
        ("not ply", b"solid cube\nfacet normal 0 0 1\n".to_vec(), "malformed PLY"),
        ("bad index", bad_index, "vertex index 9 is out of range"),
        ("negative index", negative_index, "non-negative integer"),
        ("no faces", no_faces.as_bytes().to_vec(), "no 'face' element"),
        ("no z", no_z.as_bytes().to_vec(), "lacks one of x, y, z"),
        // Found by the `ply` fuzz target: 66 M faces without properties, from no data at all,
        // made the parser hold gigabytes.
        ("empty faces beyond the data", empty_faces.into_bytes(), "element 'face' declares 66666660 entries, more than the 6 bytes"),
        ("faces beyond the data", faces_beyond.into_bytes(), "element 'face' declares 4000000000 entries"),
    ];
    for (what, bytes, expected) in cases {
        let message = parse_message(penumbra_scene::load(&write(&dir, "bad.ply", &bytes)));
        assert!(message.contains(expected), "{what}: {message}");
    }
}
