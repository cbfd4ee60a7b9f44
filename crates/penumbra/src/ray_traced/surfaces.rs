//! What a shadow ray needs of the surfaces it crosses (group 2, binding 6 of traverse.wgsl):
//! per mesh its material (or that it is opaque), per material its transmittance rule, per
//! BVH lane its triangle's texture coordinates, and the alpha of the textures cut-outs and
//! translucent surfaces read. One storage buffer of 32-bit words, made only when the scene has
//! a surface that lets light through (otherwise the walk stops at the first hit, as it always
//! did, and the buffer is one header).
//!
//! The lookup is the CPU's (`penumbra_scene::texture`, `Scene::transmittance_at`) operation for
//! operation: the lane's barycentrics from the pack test, the raw coordinates interpolated as
//! `texture::interpolate` does, the transform applied after, level 0 with the magnification
//! filter and the wraps, the alpha times the factor, then the mode's rule.

use bytemuck::{Pod, Zeroable};
use penumbra_scene::{AlphaMode, Coverage, Filter, Scene, Wrap};
use penumbra_trace::FlatBvh;

/// A mesh whose every hit stops the ray (traverse.wgsl's OPAQUE_SURFACE).
pub const OPAQUE_SURFACE: u32 = u32::MAX;
/// traverse.wgsl's SURFACE_* kinds: how a material's transmittance is found.
pub const SURFACE_UNIFORM: u32 = 0;
pub const SURFACE_MASK: u32 = 1;
pub const SURFACE_BLEND: u32 = 2;

/// `SurfaceMaterial` in traverse.wgsl, read as words.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default)]
struct GpuSurfaceMaterial {
    /// SURFACE_*.
    kind: u32,
    /// SURFACE_UNIFORM: the transmittance; otherwise the factor's alpha.
    value: f32,
    alpha_cutoff: f32,
    /// 0: `Mesh::uvs`, 1: `lightmap_uvs` (which the lane table holds, per mesh, below).
    tex_coord: u32,
    /// The image's first word in the texel table, its size, wraps (texture::Wrap order) and
    /// whether it is magnified linearly.
    texel_word: u32,
    width: u32,
    height: u32,
    wrap_s: u32,
    wrap_t: u32,
    linear: u32,
    /// KHR_texture_transform: uv' = x_axis · u + y_axis · v + translation.
    x_axis: [f32; 2],
    y_axis: [f32; 2],
    translation: [f32; 2],
}

/// Words of one material entry (traverse.wgsl's MATERIAL_WORDS).
pub const MATERIAL_WORDS: u32 = (std::mem::size_of::<GpuSurfaceMaterial>() / 4) as u32;

fn wrap_code(wrap: Wrap) -> u32 {
    match wrap {
        Wrap::Repeat => 0,
        Wrap::ClampToEdge => 1,
        Wrap::MirroredRepeat => 2,
    }
}

/// The table's words: a header of four offsets (meshes, materials, lane coordinates, texels),
/// then the four sections. `translucent` is whether any mesh lets light through; without, the
/// table is the header alone.
pub struct SurfaceTable {
    pub words: Vec<u32>,
    pub translucent: bool,
}

impl SurfaceTable {
    pub fn new(scene: &Scene, flat: &FlatBvh) -> SurfaceTable {
        let coverage: Vec<Coverage> = scene.materials.iter().map(|m| m.coverage(&scene.images)).collect();
        let translucent = scene.meshes.iter().any(|m| coverage[m.material] != Coverage::Opaque);
        if !translucent {
            return SurfaceTable { words: vec![0; 4], translucent };
        }
        let mesh_words: Vec<u32> = scene.meshes.iter().map(|m| if coverage[m.material] == Coverage::Opaque { OPAQUE_SURFACE } else { m.material as u32 }).collect();
        // The texels of the images varying surfaces read: alpha bytes, four to a word.
        let mut texels: Vec<u32> = Vec::new();
        let mut image_word: Vec<Option<u32>> = vec![None; scene.images.len()];
        let materials: Vec<GpuSurfaceMaterial> = scene
            .materials
            .iter()
            .map(|m| {
                if let Some(t) = m.uniform_transmittance(&scene.images) {
                    return GpuSurfaceMaterial { kind: SURFACE_UNIFORM, value: t, ..Default::default() };
                }
                let texture = m.base_color_texture.as_ref().expect("a varying transmittance comes from a texture");
                let image = &scene.images[texture.image];
                let texel_word = *image_word[texture.image].get_or_insert_with(|| {
                    let first = texels.len() as u32;
                    let alphas: Vec<u8> = image.rgba8.chunks_exact(4).map(|t| t[3]).collect();
                    texels.extend(alphas.chunks(4).map(|c| c.iter().enumerate().fold(0u32, |w, (i, &a)| w | (a as u32) << (8 * i))));
                    first
                });
                let matrix = texture.transform.matrix2;
                GpuSurfaceMaterial {
                    kind: if m.alpha_mode == AlphaMode::Mask { SURFACE_MASK } else { SURFACE_BLEND },
                    value: m.alpha,
                    alpha_cutoff: m.alpha_cutoff,
                    tex_coord: texture.tex_coord,
                    texel_word,
                    width: image.width,
                    height: image.height,
                    wrap_s: wrap_code(texture.sampler.wrap_s),
                    wrap_t: wrap_code(texture.sampler.wrap_t),
                    linear: (texture.sampler.mag_filter == Filter::Linear) as u32,
                    x_axis: matrix.x_axis.to_array(),
                    y_axis: matrix.y_axis.to_array(),
                    translation: texture.transform.translation.to_array(),
                }
            })
            .collect();
        let lane_uvs = lane_coordinates(scene, flat, &materials);
        let mut words = vec![0u32; 4];
        words[0] = words.len() as u32;
        words.extend(mesh_words);
        words[1] = words.len() as u32;
        words.extend_from_slice(bytemuck::cast_slice(&materials));
        words[2] = words.len() as u32;
        words.extend(lane_uvs);
        words[3] = words.len() as u32;
        words.extend(texels);
        SurfaceTable { words, translucent }
    }
}

/// Per pack, six rows of four lanes (u and v of the triangle's vertices 0, 1, 2): the raw
/// coordinates of the set its material's texture reads, zero where no texture is read.
fn lane_coordinates(scene: &Scene, flat: &FlatBvh, materials: &[GpuSurfaceMaterial]) -> Vec<u32> {
    let mut rows = vec![0f32; 24 * flat.packs.len()];
    for (p, (meshes, triangles)) in flat.pack_meshes.iter().zip(&flat.pack_triangles).enumerate() {
        for lane in 0..4 {
            let (mesh, triangle) = (meshes[lane], triangles[lane]);
            if mesh == u32::MAX {
                continue;
            }
            let mesh = &scene.meshes[mesh as usize];
            let material = &materials[mesh.material];
            if material.kind == SURFACE_UNIFORM {
                continue;
            }
            let uvs = if material.tex_coord == 0 { mesh.uvs.as_ref() } else { mesh.lightmap_uvs.as_ref() };
            let Some(uvs) = uvs else { continue };
            for (vertex, &i) in mesh.triangles[triangle as usize].iter().enumerate() {
                let uv = uvs[i as usize];
                rows[24 * p + 8 * vertex + lane] = uv.x;
                rows[24 * p + 8 * vertex + 4 + lane] = uv.y;
            }
        }
    }
    rows.into_iter().map(f32::to_bits).collect()
}
