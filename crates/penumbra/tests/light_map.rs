//! `light_map` against the reference (issue 15): S_l RMSE and misclassified pixels per scene
//! under stated bounds, and the error falling as the texel density doubles.

mod common;

use common::{Frame, foreground, misclassified, render_on, renderer, rmse};
use penumbra_gpu::GpuContext;

/// Per scene at 128², seed 3, the defaults but the density: S_l RMSE bounds at 8, 16 and 32
/// texels per metre, about 1.25 × what lavapipe measures. The error must fall with each
/// doubling.
const CONVERGENCE: &[(&str, [f64; 3])] = &[
    ("plane-sphere", [0.0680, 0.0361, 0.0272]), // lavapipe 0.0544, 0.0288, 0.0218
    ("area-light", [0.0697, 0.0336, 0.0234]),   // lavapipe 0.0558, 0.0269, 0.0187
];

#[test]
fn the_error_falls_as_the_texel_density_doubles() {
    let gpu = GpuContext::new().unwrap();
    for &(name, bounds) in CONVERGENCE {
        let scene = common::scenes::by_name(name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let reference = render_on(&r, "reference", &[]);
        let mask = foreground(&reference);
        let errors: Vec<f64> = ["8", "16", "32"]
            .iter()
            .map(|d| rmse(&render_on(&r, "light_map", &[("texels_per_metre", d), ("cache", "off")]).visibility[0], &reference.visibility[0], &mask))
            .collect();
        eprintln!("{name}: S_l RMSE at 8, 16, 32 texels/m: {errors:.5?}");
        for (i, (&e, &bound)) in errors.iter().zip(&bounds).enumerate() {
            assert!(e <= bound, "{name}: RMSE {e:.5} at {} texels/m over {bound}", 8 << i);
        }
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{name}: the error does not fall with the density: {errors:?}");
    }
}

/// Per scene at 256², seed 3, the defaults: S_l RMSE and misclassified bounds, about 1.25 × what
/// lavapipe measures (misclassified at least 3 pixels more).
const DEFAULTS: &[(&str, f64, f64)] = &[
    // scene, RMSE, misclassified
    ("plane-sphere", 0.0236, 0.00029), // lavapipe 0.01884, 0.0177 %
    // The 200 m ground caps the atlas at max_size = 4096: 13.3 texels/m, the thin distant
    // shadows a texel or two wide.
    ("columns", 0.0533, 0.00157), // lavapipe 0.04263, 0.1193 %
    ("cornell", 0.0307, 0.00026), // lavapipe 0.02459, 0.0163 %
    ("area-light", 0.0267, 0.00082), // lavapipe 0.02136, 0.0598 %
];

#[test]
fn at_the_defaults_each_scene_is_within_its_bounds() {
    let gpu = GpuContext::new().unwrap();
    for &(name, rmse_bound, misclassified_bound) in DEFAULTS {
        let scene = common::scenes::by_name(name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(256, 3));
        let reference = render_on(&r, "reference", &[]);
        let mask = foreground(&reference);
        let images = render_on(&r, "light_map", &[("cache", "off")]);
        let (e, m) = (rmse(&images.visibility[0], &reference.visibility[0], &mask), misclassified(&images.visibility[0], &reference.visibility[0], &mask));
        eprintln!("{name}: S_l RMSE {e:.5}, misclassified {:.4} %", 100.0 * m);
        assert!(e <= rmse_bound, "{name}: RMSE {e:.5} over {rmse_bound}");
        assert!(m <= misclassified_bound, "{name}: misclassified {:.4} % over {:.4} %", 100.0 * m, 100.0 * misclassified_bound);
    }
}

/// Builds light_map with `pairs` on `r`, renders a frame, and returns S_l of light 0 and what
/// its build did (`light_map/bake` or `light_map/cache_load`).
fn render_timed(r: &penumbra::Renderer<'_>, pairs: &[(&str, &str)]) -> (Vec<f32>, Vec<String>) {
    let mut technique = penumbra::build_technique("light_map", &common::sets(pairs), r).unwrap();
    let labels = technique.setup_timings().into_iter().map(|(label, _)| label).collect();
    let frame = r.render(&mut technique).unwrap();
    (r.read_images(frame).unwrap().visibility.swap_remove(0), labels)
}

#[test]
fn a_second_render_loads_the_bake_and_a_moved_light_or_a_corrupt_file_bakes_again() {
    let gpu = GpuContext::new().unwrap();
    let dir = std::env::temp_dir().join(format!("penumbra-light-map-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cache = dir.to_str().unwrap();
    let pairs = [("texels_per_metre", "8"), ("cache", cache)];
    let scene = common::scenes::by_name("plane-sphere").unwrap();
    let (first, labels) = render_timed(&renderer(&gpu, &scene, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/bake".to_string()), "{labels:?}");
    // From another camera (another renderer, another size): the same atlas, loaded.
    let mut other_view = scene.clone();
    other_view.cameras[0] = penumbra_scene::Camera::look_at("other", glam::Vec3::new(6.0, 3.0, 4.0), glam::Vec3::ZERO, glam::Vec3::Y, scene.cameras[0].projection);
    let (_, labels) = render_timed(&renderer(&gpu, &other_view, Frame::square(64, 3)), &pairs);
    assert!(labels.contains(&"light_map/cache_load".to_string()), "the second render baked again: {labels:?}");
    let (again, labels) = render_timed(&renderer(&gpu, &scene, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/cache_load".to_string()), "{labels:?}");
    assert_eq!(first, again, "the loaded atlas renders what the baked one did");
    // A moved light misses.
    let mut moved = scene.clone();
    if let penumbra_scene::LightKind::Point { ws_position, .. } = &mut moved.lights[0].kind {
        *ws_position += glam::Vec3::new(0.5, 0.0, 0.0);
    }
    let (_, labels) = render_timed(&renderer(&gpu, &moved, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/bake".to_string()), "a moved light hit the cache: {labels:?}");
    // A corrupt file: a warning and a rebake.
    for entry in std::fs::read_dir(&dir).unwrap() {
        std::fs::write(entry.unwrap().path(), b"not an EXR").unwrap();
    }
    let (rebaked, labels) = render_timed(&renderer(&gpu, &scene, Frame::square(96, 3)), &pairs);
    assert!(labels.contains(&"light_map/bake".to_string()), "{labels:?}");
    assert_eq!(first, rebaked);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_debug_aovs_show_the_atlas_and_a_density_that_doubles_with_it() {
    let gpu = GpuContext::new().unwrap();
    let scene = common::scenes::by_name("plane-sphere").unwrap();
    let r = renderer(&gpu, &scene, Frame::square(96, 3));
    let mut densities = Vec::new();
    for d in ["8", "16"] {
        let mut technique = penumbra::build_technique("light_map", &common::sets(&[("texels_per_metre", d), ("cache", "off")]), &r).unwrap();
        let frame = r.render(&mut technique).unwrap();
        let aovs = r.debug_aovs(&mut technique, &["light_map", "texel_density"]).unwrap();
        let images = r.read_images(frame).unwrap();
        let atlas = aovs.iter().find(|a| a.name == "light_map").unwrap();
        let (w, h) = atlas.size.expect("the atlas has its own size");
        let charts = &atlas.channels.iter().find(|(n, _)| n == "charts").unwrap().1;
        assert_eq!(charts.len(), (w * h) as usize);
        let borders = charts.iter().filter(|&&c| c > 0.5).count();
        assert!(borders > 100 && borders < charts.len() / 2, "{borders} border texels of {}", charts.len());
        let density = &aovs.iter().find(|a| a.name == "texel_density").unwrap().channels[0].1;
        let surface: Vec<f32> = (0..density.len()).filter(|&i| images.ws_position[i].is_some()).map(|i| density[i]).collect();
        assert!(surface.iter().all(|&x| x > 0.0), "a surface pixel without a density");
        densities.push(surface.iter().map(|&x| x as f64).sum::<f64>() / surface.len() as f64);
    }
    let ratio = densities[1] / densities[0];
    eprintln!("texel_density: mean {:.3} and {:.3} texels per pixel at 8 and 16 texels/m (× {ratio:.3})", densities[0], densities[1]);
    assert!((ratio - 2.0).abs() < 0.05, "doubling texels_per_metre should double the density: × {ratio}");
}

/// A hand-made glTF (.gltf + .bin): a 6 m ground quad and a 1 m roof square above it, both
/// with TEXCOORD_1 (the ground in [0.3, 0.7]², the roof in `roof_uv`²), no lights or cameras
/// (the tests add them).
fn write_gltf_with_texcoord_1(dir: &std::path::Path, roof_uv: (f32, f32)) -> std::path::PathBuf {
    let quad = |y: f32, h: f32| [[-h, y, -h], [h, y, -h], [h, y, h], [-h, y, h]];
    let uv = |lo: f32, hi: f32| [[lo, lo], [hi, lo], [hi, hi], [lo, hi]];
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push = |bytes: Vec<u8>| {
        views.push((bin.len(), bytes.len()));
        bin.extend(bytes);
    };
    let floats = |v: &[[f32; 3]]| v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let floats2 = |v: &[[f32; 2]]| v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    for (y, h, lo, hi) in [(0.0, 3.0, 0.3, 0.7), (1.0, 0.5, roof_uv.0, roof_uv.1)] {
        push(floats(&quad(y, h)));
        push(floats(&[[0.0, 1.0, 0.0]; 4]));
        push(floats2(&uv(lo, hi)));
        push([0u16, 2, 1, 0, 3, 2].iter().flat_map(|i| i.to_le_bytes()).collect());
    }
    std::fs::write(dir.join("scene.bin"), &bin).unwrap();
    let views_json: Vec<String> = views.iter().map(|(o, l)| format!(r#"{{"buffer":0,"byteOffset":{o},"byteLength":{l}}}"#)).collect();
    let mut accessors = Vec::new();
    for (m, (y, h)) in [(0.0f32, 3.0f32), (1.0, 0.5)].iter().enumerate() {
        let v = 4 * m;
        accessors.push(format!(r#"{{"bufferView":{},"componentType":5126,"count":4,"type":"VEC3","min":[{},{y},{}],"max":[{h},{y},{h}]}}"#, v, -h, -h));
        accessors.push(format!(r#"{{"bufferView":{},"componentType":5126,"count":4,"type":"VEC3"}}"#, v + 1));
        accessors.push(format!(r#"{{"bufferView":{},"componentType":5126,"count":4,"type":"VEC2"}}"#, v + 2));
        accessors.push(format!(r#"{{"bufferView":{},"componentType":5123,"count":6,"type":"SCALAR"}}"#, v + 3));
    }
    let mesh = |m: usize, name: &str| format!(r#"{{"name":"{name}","primitives":[{{"attributes":{{"POSITION":{},"NORMAL":{},"TEXCOORD_1":{}}},"indices":{}}}]}}"#, 4 * m, 4 * m + 1, 4 * m + 2, 4 * m + 3);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0,1]}}],"nodes":[{{"mesh":0}},{{"mesh":1}}],"meshes":[{},{}],"accessors":[{}],"bufferViews":[{}],"buffers":[{{"uri":"scene.bin","byteLength":{}}}]}}"#,
        mesh(0, "ground"),
        mesh(1, "roof"),
        accessors.join(","),
        views_json.join(","),
        bin.len()
    );
    let path = dir.join("texcoord1.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn a_scene_with_its_own_texcoord_1_is_baked_on_it() {
    let gpu = GpuContext::new().unwrap();
    let dir = std::env::temp_dir().join(format!("penumbra-texcoord1-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut scene = penumbra_scene::load(&write_gltf_with_texcoord_1(&dir, (0.05, 0.15))).unwrap();
    assert!(scene.meshes.iter().all(|m| m.lightmap_uvs.is_some()), "the loader keeps TEXCOORD_1");
    scene.lights.push(penumbra_scene::Light { name: "point".into(), kind: penumbra_scene::LightKind::Point { ws_position: glam::Vec3::new(0.8, 4.0, 0.4), intensity: glam::Vec3::splat(20.0) } });
    let projection = penumbra_scene::Projection::Perspective { yfov: 0.9, aspect: None, znear: 0.1, zfar: Some(50.0) };
    scene.cameras.push(penumbra_scene::Camera::look_at("main", glam::Vec3::new(0.0, 5.0, 5.0), glam::Vec3::ZERO, glam::Vec3::Y, projection));
    let r = renderer(&gpu, &scene, Frame::square(128, 3));
    let mut technique = penumbra::build_technique("light_map", &common::sets(&[("cache", "off")]), &r).unwrap();
    let frame = r.render(&mut technique).unwrap();
    let aovs = r.debug_aovs(&mut technique, &["light_map"]).unwrap();
    let images = r.read_images(frame).unwrap();
    // Every chart border lies in the file's two regions: the file's coordinates were used.
    let (w, h) = aovs[0].size.unwrap();
    let charts = &aovs[0].channels.iter().find(|(n, _)| n == "charts").unwrap().1;
    let inside = |v: f32, lo: f32, hi: f32, side: u32| v >= lo * side as f32 - 2.0 && v <= hi * side as f32 + 2.0;
    let stray = (0..charts.len())
        .filter(|&i| charts[i] > 0.5)
        .filter(|&i| {
            let (x, y) = ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
            let in_ground = inside(x, 0.3, 0.7, w) && inside(y, 0.3, 0.7, h);
            let in_roof = inside(x, 0.05, 0.15, w) && inside(y, 0.05, 0.15, h);
            !(in_ground || in_roof)
        })
        .count();
    assert_eq!(stray, 0, "{stray} chart-border texels outside the file's TEXCOORD_1 regions");
    // And the shadow is the reference's.
    let reference = render_on(&r, "reference", &[]);
    let mask = foreground(&reference);
    let shadowed = (0..mask.len()).filter(|&i| mask[i] && reference.visibility[0][i] < 0.5).count();
    let off = misclassified(&images.visibility[0], &reference.visibility[0], &mask);
    eprintln!("TEXCOORD_1 scene: {w} × {h} atlas, misclassified {:.3} % ({shadowed} shadowed pixels)", 100.0 * off);
    assert!(shadowed > 300, "the roof's shadow is not in view ({shadowed} pixels)");
    // The file's charts give the ground 13 texels per metre and no padding of its own: 0.31 %
    // on lavapipe, texel-wide shadow edges.
    assert!(off <= 0.005, "misclassified {:.3} %", 100.0 * off);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn overlapping_texcoord_1_charts_fall_back_and_degenerate_ones_stay_unbaked() {
    let dir = std::env::temp_dir().join(format!("penumbra-texcoord1-overlap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The roof's chart on top of the ground's.
    let scene = penumbra_scene::load(&write_gltf_with_texcoord_1(&dir, (0.4, 0.6))).unwrap();
    assert!(penumbra::light_map::from_file(&scene, 32.0, 4096).is_none(), "overlapping charts were used");
    let fine = penumbra_scene::load(&write_gltf_with_texcoord_1(&dir, (0.05, 0.15))).unwrap();
    assert_eq!(penumbra::light_map::from_file(&fine, 32.0, 4096).map(|a| a.unbaked), Some(vec![false, false]));
    // A roof whose coordinates are one point: left unbaked (drawn lit), the ground still baked.
    let flat = penumbra_scene::load(&write_gltf_with_texcoord_1(&dir, (0.05, 0.05))).unwrap();
    assert_eq!(penumbra::light_map::from_file(&flat, 32.0, 4096).map(|a| a.unbaked), Some(vec![false, true]));
    let _ = std::fs::remove_dir_all(&dir);
}
