//! Small scenes and helpers shared by the integration tests.

#![allow(dead_code)] // each test binary uses its own subset

use glam::{Vec2, Vec3};
use penumbra_scene::shapes::{self, Geometry};
use penumbra_scene::{AlphaMode, AreaLight, AreaShape, Filter, Image, Light, LightKind, Material, Sampler, Scene, TextureRef, Wrap};
use penumbra_trace::{LightBuffers, Progress, ReferenceScene, ReferenceSettings, ShadingPoint, gbuffer_lighting};
use std::sync::atomic::AtomicBool;

/// A scene of grey single-sided meshes and the given lights (area lights get their emitter
/// mesh appended, as the built-in scenes do).
pub fn scene(meshes: Vec<Geometry>, lights: Vec<LightKind>) -> Scene {
    let mut scene = Scene { name: "test".into(), ..Default::default() };
    scene.materials.push(Material {
        name: "grey".into(),
        base_color: Vec3::splat(0.5),
        emission: Vec3::ZERO,
        double_sided: false,
        ..Default::default()
    });
    for (i, g) in meshes.into_iter().enumerate() {
        scene.meshes.push(g.into_mesh(&format!("mesh {i}"), 0));
    }
    for (i, kind) in lights.into_iter().enumerate() {
        scene.lights.push(Light { name: format!("light {i}"), kind });
    }
    scene
}

/// Adds a one-sided area light of `shape` with its emitter mesh; returns the light's index.
pub fn add_area_light(scene: &mut Scene, shape: AreaShape, radiance: Vec3, two_sided: bool) -> usize {
    let (ws_positions, ws_normals, triangles) = shapes::area_light_mesh(&shape);
    add_emitter_mesh(scene, Geometry { ws_positions, ws_normals, triangles }, shape, radiance, two_sided)
}

/// Adds `geometry` as an emissive mesh and an area light of `shape` on it.
pub fn add_emitter_mesh(
    scene: &mut Scene,
    geometry: Geometry,
    shape: AreaShape,
    radiance: Vec3,
    two_sided: bool,
) -> usize {
    scene.materials.push(Material {
        name: "emitter".into(),
        base_color: Vec3::ZERO,
        emission: radiance,
        double_sided: two_sided,
        ..Default::default()
    });
    scene.meshes.push(geometry.into_mesh("emitter", scene.materials.len() - 1));
    let area = AreaLight { shape, radiance, two_sided, mesh: scene.meshes.len() - 1 };
    scene.lights.push(Light { name: "area".into(), kind: LightKind::Area(area) });
    scene.lights.len() - 1
}

/// Adds `material` to the scene; returns its index.
pub fn add_material(scene: &mut Scene, material: Material) -> usize {
    scene.materials.push(material);
    scene.materials.len() - 1
}

/// A double-sided material of `mode` and `baseColorFactor` alpha `alpha`, grey.
pub fn alpha_material(mode: AlphaMode, alpha: f32) -> Material {
    Material { name: format!("{mode:?} {alpha}"), base_color: Vec3::splat(0.5), alpha, alpha_mode: mode, double_sided: true, ..Default::default() }
}

/// Adds `image` to the scene and returns a texture of it read with `filter` and `wrap` on both
/// axes from `TEXCOORD_0`, untransformed.
pub fn add_texture(scene: &mut Scene, image: Image, filter: Filter, wrap: Wrap) -> TextureRef {
    scene.images.push(image);
    let sampler = Sampler { mag_filter: filter, min_filter: filter, mipmap_filter: None, wrap_s: wrap, wrap_t: wrap };
    TextureRef::new(scene.images.len() - 1, sampler)
}

/// A white image of `width` × `height` texels with these alphas (row-major, top row first).
pub fn alpha_image(width: u32, height: u32, alphas: &[u8]) -> Image {
    Image::new("alpha", width, height, alphas.iter().flat_map(|&a| [255, 255, 255, a]).collect())
}

/// Adds the square [x0, x0 + size] × [z0, z0 + size] at height y (`corner` = (x0, y, z0)),
/// facing up, with texture coordinates u = (x − x0) / size, v = (z − z0) / size; returns the
/// mesh index. Its two triangles share the diagonal u + v = 1.
pub fn add_sheet(scene: &mut Scene, corner: Vec3, size: f32, material: usize) -> usize {
    let h = size / 2.0;
    let mut mesh = shapes::quad(corner + Vec3::new(h, 0.0, h), Vec3::X * h, -Vec3::Z * h).into_mesh("sheet", material);
    mesh.uvs = Some(mesh.ws_positions.iter().map(|p| Vec2::new((p.x - corner.x) / size, (p.z - corner.z) / size)).collect());
    scene.meshes.push(mesh);
    scene.meshes.len() - 1
}

pub fn no_progress(_: Progress) {}

/// G-buffer mode on explicit points, never cancelled.
pub fn lighting(reference: &ReferenceScene, points: &[(Vec3, Vec3)], light_samples: u32, seed: u64) -> LightBuffers {
    let points: Vec<Option<ShadingPoint>> = points.iter().map(|&(p, n)| Some(ShadingPoint::at(p, n))).collect();
    let settings = ReferenceSettings { light_samples, seed };
    gbuffer_lighting(reference, &points, &settings, &no_progress, &AtomicBool::new(false)).expect("not cancelled")
}

/// Mean and standard error of the mean of `values` (the sample variance over n − 1).
pub fn mean_and_standard_error(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (variance / n).sqrt())
}
