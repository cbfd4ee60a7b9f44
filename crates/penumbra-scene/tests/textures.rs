//! Base color textures through the glTF loader: PNG and JPEG by uri, bufferView and data URI,
//! samplers, KHR_texture_transform, alpha modes; hostile images are errors (or warnings with
//! the material's factor), never panics or allocations past the caps.

mod common;

use common::{Buffer, jpeg, parse_message, png, textured_document, write_gltf};
use glam::{Affine2, Vec2};
use image::ExtendedColorType as Color;
use penumbra_scene::{AlphaMode, Filter, LoadOptions, Sampler, Scene, Wrap};
use serde_json::{Value, json};

/// A 2 × 2 RGBA image whose texels differ in every channel.
const TEXELS: [u8; 16] = [255, 0, 0, 255, 0, 255, 0, 170, 0, 0, 255, 85, 10, 20, 30, 0];

/// Writes `files` (relative to the scene's folder, `scene/` in the test's folder) and the
/// textured triangle with `rest(buffer)` (materials, textures, images, samplers), and loads it.
fn load_textured_with(test: &str, files: &[(&str, &[u8])], options: &LoadOptions, rest: impl FnOnce(&mut Buffer) -> Value) -> penumbra_scene::Result<Scene> {
    let dir = common::temp_dir(test).join("scene");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in files {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
    let mut buffer = Buffer::default();
    let rest = rest(&mut buffer);
    let doc = textured_document(&mut buffer, "t.bin", rest);
    penumbra_scene::load_with(&write_gltf(&dir, "t.gltf", &doc, "t.bin", &buffer.bytes), options)
}

fn load_textured(test: &str, files: &[(&str, &[u8])], rest: impl FnOnce(&mut Buffer) -> Value) -> penumbra_scene::Result<Scene> {
    load_textured_with(test, files, &LoadOptions::default(), rest)
}

/// One material whose base color texture is texture 0 of image 0, `image`.
fn one_texture(image: Value) -> Value {
    json!({
        "materials": [{ "name": "m", "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
        "textures": [{ "source": 0 }],
        "images": [image],
    })
}

fn rgba_png() -> Vec<u8> {
    png(2, 2, Color::Rgba8, &TEXELS)
}

#[test]
fn png_and_jpeg_load_by_uri_buffer_view_and_data_uri() {
    let file = rgba_png();
    let by_uri = load_textured("png_uri", &[("tex/a.png", &file)], |_| one_texture(json!({ "uri": "tex/a.png" }))).unwrap();
    let image = &by_uri.images[0];
    assert_eq!((image.name.as_str(), image.width, image.height, &image.rgba8[..]), ("tex/a.png", 2, 2, &TEXELS[..]));
    let texture = by_uri.materials[0].base_color_texture.as_ref().unwrap();
    assert_eq!((texture.image, texture.sampler, texture.tex_coord, texture.transform), (0, Sampler::default(), 0, Affine2::IDENTITY));

    let by_view = load_textured("png_view", &[], |buffer| {
        let view = buffer.view(&rgba_png());
        one_texture(json!({ "bufferView": view, "mimeType": "image/png", "name": "packed" }))
    })
    .unwrap();
    assert_eq!((by_view.images[0].name.as_str(), &by_view.images[0].rgba8[..]), ("packed", &TEXELS[..]));

    let uri = format!("data:image/png;base64,{}", common::base64(&file));
    let by_data = load_textured("png_data", &[], |_| one_texture(json!({ "uri": uri }))).unwrap();
    assert_eq!((by_data.images[0].name.as_str(), &by_data.images[0].rgba8[..]), ("image 0", &TEXELS[..]));

    let photo = jpeg(2, 2, &[200, 100, 50].repeat(4));
    let by_jpeg = load_textured("jpeg_uri", &[("b.jpg", &photo)], |_| one_texture(json!({ "uri": "b.jpg" }))).unwrap();
    let image = &by_jpeg.images[0];
    assert_eq!((image.width, image.height, image.uniform_alpha), (2, 2, Some(255)));
    for texel in image.rgba8.chunks_exact(4) {
        assert!(texel.iter().zip([200u8, 100, 50, 255]).all(|(&a, b)| a.abs_diff(b) <= 3), "{texel:?}");
    }
}

#[test]
fn grey_and_16_bit_pngs_become_rgba8() {
    let grey = png(2, 2, Color::L8, &[0, 64, 128, 255]);
    let wide: Vec<u8> = [0xFFFFu16, 0x0000, 0x8080, 0x1234].iter().flat_map(|v| v.to_ne_bytes()).collect();
    let rgba16 = png(1, 1, Color::Rgba16, &wide);
    let grey_alpha16 = png(1, 1, Color::La16, &wide[..4]);
    let cases: [(&[u8], &[u8]); 3] = [
        (&grey, &[0, 0, 0, 255, 64, 64, 64, 255, 128, 128, 128, 255, 255, 255, 255, 255]),
        (&rgba16, &[255, 0, 128, 18]),
        (&grey_alpha16, &[255, 255, 255, 0]),
    ];
    for (i, (file, expected)) in cases.into_iter().enumerate() {
        let scene = load_textured(&format!("wide_{i}"), &[("t.png", file)], |_| one_texture(json!({ "uri": "t.png" }))).unwrap();
        assert_eq!(&scene.images[0].rgba8[..], expected, "case {i}");
    }
}

#[test]
fn every_sampler_filter_and_wrap_maps_to_its_sampler() {
    use Filter::{Linear, Nearest};
    let sampler = |mag, min, mip, wrap_s, wrap_t| Sampler { mag_filter: mag, min_filter: min, mipmap_filter: mip, wrap_s, wrap_t };
    let cases = [
        (json!({}), Sampler::default()),
        (json!({ "magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33648 }), sampler(Nearest, Nearest, None, Wrap::ClampToEdge, Wrap::MirroredRepeat)),
        (json!({ "magFilter": 9729, "minFilter": 9729 }), sampler(Linear, Linear, None, Wrap::Repeat, Wrap::Repeat)),
        (json!({ "minFilter": 9984 }), sampler(Linear, Nearest, Some(Nearest), Wrap::Repeat, Wrap::Repeat)),
        (json!({ "minFilter": 9985 }), sampler(Linear, Linear, Some(Nearest), Wrap::Repeat, Wrap::Repeat)),
        (json!({ "minFilter": 9986 }), sampler(Linear, Nearest, Some(Linear), Wrap::Repeat, Wrap::Repeat)),
        (json!({ "magFilter": 9728, "minFilter": 9987, "wrapS": 10497, "wrapT": 33071 }), sampler(Nearest, Linear, Some(Linear), Wrap::Repeat, Wrap::ClampToEdge)),
    ];
    let n = cases.len();
    let rest = json!({
        // One material per sampler, and a last one whose texture has none.
        "materials": (0..=n).map(|i| json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": i } } })).collect::<Vec<_>>(),
        "textures": (0..=n).map(|i| if i < n { json!({ "source": 0, "sampler": i }) } else { json!({ "source": 0 }) }).collect::<Vec<_>>(),
        "samplers": cases.iter().map(|(json, _)| json.clone()).collect::<Vec<_>>(),
        "images": [{ "uri": "t.png" }],
    });
    let scene = load_textured("samplers", &[("t.png", &rgba_png())], |_| rest).unwrap();
    assert_eq!(scene.images.len(), 1, "every texture shares the one image, decoded once");
    for (i, (json, expected)) in cases.iter().enumerate() {
        assert_eq!(scene.materials[i].base_color_texture.as_ref().unwrap().sampler, *expected, "sampler {json}");
    }
    assert_eq!(scene.materials[n].base_color_texture.as_ref().unwrap().sampler, Sampler::default());
}

#[test]
fn texture_transform_maps_to_the_affine_and_its_tex_coord_overrides() {
    let (offset, rotation, scale) = ([0.25f32, -0.5], 0.3f32, [2.0f32, 3.0]);
    // A 4 × 4 image whose alphas are 16 × the texel's index.
    let texels: Vec<u8> = (0..16u8).flat_map(|i| [i, i, i, 16 * i]).collect();
    let rest = json!({
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": {
            "index": 0,
            "texCoord": 0,
            "extensions": { "KHR_texture_transform": { "offset": offset, "rotation": rotation, "scale": scale, "texCoord": 1 } },
        } } }],
        "textures": [{ "source": 0, "sampler": 0 }],
        "samplers": [{ "magFilter": 9728, "minFilter": 9728 }],
        "images": [{ "uri": "ramp.png" }],
        "extensionsUsed": ["KHR_texture_transform"],
    });
    let scene = load_textured("transform", &[("ramp.png", &png(4, 4, Color::Rgba8, &texels))], |_| rest).unwrap();
    let texture = scene.materials[0].base_color_texture.as_ref().unwrap();
    assert_eq!(texture.tex_coord, 1, "the extension's texCoord overrides the textureInfo's");
    // KHR_texture_transform's matrix: translation · rotation (rows (cos, sin), (−sin, cos)) · scale.
    let (sin, cos) = rotation.sin_cos();
    let by_hand = |uv: Vec2| {
        let (u, v) = (scale[0] * uv.x, scale[1] * uv.y);
        Vec2::new(cos * u + sin * v + offset[0], -sin * u + cos * v + offset[1])
    };
    for uv in [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::new(0.37, 0.81)] {
        assert!(texture.transform.transform_point2(uv).abs_diff_eq(by_hand(uv), 1e-6), "{uv}");
    }
    // The lookup reads the texel under the transformed point: TEXCOORD_1 is (0.5, 0.5) everywhere.
    let moved = by_hand(Vec2::splat(0.5));
    let (x, y) = ((moved.x * 4.0).floor().rem_euclid(4.0) as usize, (moved.y * 4.0).floor().rem_euclid(4.0) as usize);
    let expected = (16 * (4 * y + x)) as f32 / 255.0;
    assert_eq!(texture.sample_alpha(&scene.images, Vec2::splat(0.5)), expected);
    assert_eq!(scene.alpha_at(0, 0, 0.2, 0.3), expected);
}

#[test]
fn alpha_mode_cutoff_factor_alpha_and_sidedness_are_read() {
    let rest = json!({ "materials": [
        { "name": "cut", "alphaMode": "MASK", "alphaCutoff": 0.3, "pbrMetallicRoughness": { "baseColorFactor": [1.0, 1.0, 1.0, 0.75] } },
        { "name": "glass", "alphaMode": "BLEND", "doubleSided": true, "pbrMetallicRoughness": { "baseColorFactor": [0.25, 0.5, 1.0, 0.25] } },
        { "name": "plain" },
    ] });
    let scene = load_textured("alpha", &[], |_| rest).unwrap();
    let [cut, glass, plain] = [0, 1, 2].map(|i| &scene.materials[i]);
    assert_eq!((cut.alpha_mode, cut.alpha_cutoff, cut.alpha, cut.double_sided), (AlphaMode::Mask, 0.3, 0.75, false));
    assert_eq!((glass.alpha_mode, glass.alpha, glass.double_sided), (AlphaMode::Blend, 0.25, true));
    assert_eq!(scene.transmittance_at(1, 0, 0.2, 0.2), 0.75);
    assert_eq!((plain.alpha_mode, plain.alpha_cutoff, plain.alpha), (AlphaMode::Opaque, 0.5, 1.0));
}

#[test]
fn only_the_images_materials_use_are_read_and_other_slots_are_ignored() {
    let rest = json!({
        "materials": [{
            "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "metallicRoughnessTexture": { "index": 1 } },
            "normalTexture": { "index": 1 },
            "occlusionTexture": { "index": 2 },
            "emissiveTexture": { "index": 2 },
        }],
        "textures": [{ "source": 0 }, { "source": 1 }, { "source": 2 }],
        // Damaged and missing images that only the ignored slots use are never read.
        "images": [{ "uri": "ok.png" }, { "uri": "junk.png" }, { "uri": "absent.png" }],
    });
    let scene = load_textured("unused", &[("ok.png", &rgba_png()), ("junk.png", b"\x89PNG\r\n\x1a\n broken")], |_| rest).unwrap();
    assert_eq!(scene.images.len(), 1);
    assert_eq!(scene.materials[0].base_color_texture.as_ref().map(|t| t.image), Some(0));
}

#[test]
fn an_image_outside_the_scene_folder_loads_when_allowed() {
    let file = rgba_png();
    let outside = |options: &LoadOptions| load_textured_with("outside_image", &[("../up.png", &file)], options, |_| one_texture(json!({ "uri": "../up.png" })));
    let message = parse_message(outside(&LoadOptions::default()));
    assert!(message.contains("image 0 URI '../up.png' climbs out") && message.contains("--allow-outside-paths"), "{message}");
    let scene = outside(&LoadOptions { allow_outside_paths: true }).unwrap();
    assert_eq!(&scene.images[0].rgba8[..], &TEXELS[..]);
}

#[test]
fn huge_declared_sizes_are_errors_before_any_allocation() {
    let before = common::peak_memory();
    let cases: [(&str, Vec<u8>, &[&str]); 3] = [
        ("wide.png", common::png_declaring(100_000, 100_000), &["image 0 ('wide.png')", "PNG header declares 100000 × 100000", "cap of 16384 on a side"]),
        ("wide.jpg", common::jpeg_declaring(65_000, 65_000), &["image 0 ('wide.jpg')", "JPEG header declares 65000 × 65000", "cap of 16384"]),
        // 9000² RGBA is 309 MiB from a few dozen bytes of compressed data: a deflate bomb.
        ("bomb.png", common::png_declaring(9_000, 9_000), &["image 0 ('bomb.png')", "9000 × 9000", "309 MiB decoded", "cap of 256 MiB per image"]),
    ];
    for (i, (name, file, expected)) in cases.iter().enumerate() {
        let started = std::time::Instant::now();
        let message = parse_message(load_textured(&format!("huge_{i}"), &[(name, file)], |_| one_texture(json!({ "uri": name }))));
        assert!(expected.iter().all(|e| message.contains(e)), "{name}: {message}");
        assert!(started.elapsed().as_secs_f32() < 2.0, "{name}: refused after {:?}", started.elapsed());
    }
    if let (Some(before), Some(after)) = (before, common::peak_memory()) {
        assert!(after < before + (64 << 20), "peak memory grew from {before} to {after} bytes");
    }
}

#[test]
fn damaged_pngs_and_jpegs_are_errors_naming_the_image() {
    let file = rgba_png();
    let mut bad_crc = file.clone();
    // The last byte of IHDR's data (its interlace method): the chunk's CRC no longer matches.
    bad_crc[28] ^= 0x01;
    let photo = jpeg(16, 16, &[90; 768]);
    let mut scrambled = photo.clone();
    let sof = scrambled.windows(2).position(|w| w == [0xFF, 0xC0]).unwrap();
    // Zero components in the frame header.
    scrambled[sof + 9] = 0;
    let texels: Vec<u8> = (0..64 * 64 * 3).map(|i| (i * 7 % 251) as u8).collect();
    let (big, noise) = (png(64, 64, Color::Rgb8, &texels), jpeg(64, 64, &texels));
    let cases: [(&str, Vec<u8>, &str); 7] = [
        ("cut.png", file[..file.len() / 2].to_vec(), "PNG"),
        ("cut data.png", big[..big.len() / 2].to_vec(), "cannot decode its PNG data"),
        ("crc.png", bad_crc, "PNG"),
        ("cut.jpg", photo[..20].to_vec(), "JPEG"),
        // Cut in its scan: the decoder would fill the rest with grey.
        ("cut scan.jpg", noise[..noise.len() * 3 / 4].to_vec(), "JPEG data stops before the end-of-image marker"),
        ("frame.jpg", scrambled, "JPEG"),
        // Named a PNG by its extension, but not one.
        ("fake.png", b"GIF89a not a png".to_vec(), "not a PNG file"),
    ];
    for (i, (name, bytes, expected)) in cases.iter().enumerate() {
        let message = parse_message(load_textured(&format!("damaged_{i}"), &[(name, bytes)], |_| one_texture(json!({ "uri": name }))));
        assert!(message.contains(&format!("image 0 ('{name}')")) && message.contains(expected), "{name}: {message}");
        assert!(!message.contains('\n') && message.ends_with('.') && !message.ends_with(".."), "{name}: one sentence: {message}");
    }
    let message = parse_message(load_textured("declared_png", &[], |buffer| {
        let view = buffer.view(b"certainly not a png");
        one_texture(json!({ "bufferView": view, "mimeType": "image/png" }))
    }));
    assert!(message.contains("image 0 is declared image/png but its bytes are not a PNG file"), "{message}");
}

/// Found by the `image` fuzz target: a progressive JPEG with 2 × 2 chroma subsampling on which
/// zune-jpeg 0.5.15's AVX2 upsampler asserts. The panic is contained: an error naming the image
/// (on machines without AVX2 the scalar path decodes it or refuses it; it never panics).
#[test]
fn a_jpeg_that_panics_the_decoder_is_an_error_naming_the_image() {
    let file = include_bytes!("data/zune-jpeg-upsampler-panic.jpg");
    let loaded = load_textured("decoder_panic", &[("progressive.jpg", file)], |_| one_texture(json!({ "uri": "progressive.jpg" })));
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    if avx2 {
        let message = parse_message(loaded);
        assert!(message.contains("image 0 ('progressive.jpg'): its JPEG data broke the decoder"), "{message}");
        assert!(!message.contains('\n') && message.ends_with('.'), "one sentence: {message}");
    }
}

#[test]
fn formats_penumbra_does_not_decode_fall_back_to_the_factor() {
    let untextured = |scene: Scene| scene.materials[0].base_color_texture.is_none() && scene.images.is_empty();
    let ktx2 = load_textured("ktx2", &[], |buffer| {
        let view = buffer.view(b"\xabKTX 20\xbb\r\n\x1a\n");
        one_texture(json!({ "bufferView": view, "mimeType": "image/ktx2" }))
    });
    assert!(untextured(ktx2.unwrap()));
    let webp = load_textured("webp", &[("a.webp", b"RIFF\x10\0\0\0WEBPVP8 ")], |_| one_texture(json!({ "uri": "a.webp" })));
    assert!(untextured(webp.unwrap()));
    // A texture whose only source is KHR_texture_basisu (optional): the factor.
    let basisu = load_textured("basisu_optional", &[], |_| {
        let mut rest = one_texture(json!({ "uri": "a.ktx2", "mimeType": "image/ktx2" }));
        rest["textures"] = json!([{ "extensions": { "KHR_texture_basisu": { "source": 0 } } }]);
        rest["extensionsUsed"] = json!(["KHR_texture_basisu"]);
        rest
    });
    assert!(untextured(basisu.unwrap()));
    // EXT_texture_webp with a PNG fallback source: the PNG.
    let with_fallback = load_textured("webp_fallback", &[("f.png", &rgba_png())], |_| {
        let mut rest = one_texture(json!({ "uri": "f.png" }));
        rest["images"] = json!([{ "uri": "f.png" }, { "uri": "f.webp", "mimeType": "image/webp" }]);
        rest["textures"] = json!([{ "source": 0, "extensions": { "EXT_texture_webp": { "source": 1 } } }]);
        rest["extensionsUsed"] = json!(["EXT_texture_webp"]);
        rest
    });
    assert_eq!(&with_fallback.unwrap().images[0].rgba8[..], &TEXELS[..]);
    // A coordinate set penumbra does not read.
    let set_2 = load_textured("texcoord_2", &[("t.png", &rgba_png())], |_| {
        let mut rest = one_texture(json!({ "uri": "t.png" }));
        rest["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(2);
        rest
    });
    assert!(set_2.unwrap().materials[0].base_color_texture.is_none());
}
