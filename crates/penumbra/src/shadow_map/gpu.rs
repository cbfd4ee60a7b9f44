//! The GPU structs of `shadow_map` and the constants its WGSL shares with Rust.

use super::atlas::Atlas;
use super::bias::Bias;
use super::filter::{self, Filter, FilterKind};
use super::light_space::{Face, Layout, LightProjection, texture_from_clip};
use super::moments::{ESM_C, MomentsKind};
use crate::frame::View;
use bytemuck::{Pod, Zeroable};
use glam::Vec4;
use penumbra_gpu::wgsl::{self, Value};

/// The fraction of each cascade, at its far end, over which the lookup blends into the next.
pub const CASCADE_BLEND: f32 = 0.1;

/// `ShadowLight` in lookup.wgsl: one light's faces and how the lookup reads them.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuShadowLight {
    /// Per face: texture (u, v, reversed-Z depth) from world; paraboloid faces: light from
    /// world (the rest of their mapping is paraboloid.wgsl's).
    pub texture_from_world: [[[f32; 4]; 4]; 6],
    pub world_from_texture: [[[f32; 4]; 4]; 6],
    /// Perspective maps: the point the map is rendered from.
    pub ws_position: [f32; 3],
    /// A [`Layout`] (`LAYOUT_*` in WGSL).
    pub face_layout: u32,
    /// The normal offset in texels (× sin θ at the receiver).
    pub normal_offset_texels: f32,
    /// The comparison's relative depth tolerance.
    pub relative_bias: f32,
    /// A face's side in texels.
    pub face_texels: f32,
    /// Poisson: the disk's radius; VSM, ESM: the blur's radius; in texels.
    pub kernel_radius_texels: f32,
    /// The atlas's width and height in texels.
    pub atlas_texels: [f32; 2],
    /// PCSS: metres for perspective maps, the tangent of the angular diameter for directional.
    pub light_size: f32,
    /// Linear depth units per metre: 1 / far, or 1 / the scene's extent along a directional
    /// light (moments.wgsl's depth; paraboloids' depth is 1 − this · distance).
    pub depth_per_metre: f32,
    /// Directional: metres along the light from the scene's extent nearest it, `dot(plane, (p, 1))`.
    pub depth_plane: [f32; 4],
    /// 1 for perspective maps (depth is the distance from the light), 0 for directional ones.
    pub perspective: u32,
    /// Faces per atlas row, and the light's face count.
    pub atlas_columns: u32,
    pub face_count: u32,
    /// [`CASCADE_BLEND`].
    pub cascade_blend: f32,
    /// Cascades: the view depth where each ends.
    pub cascade_ends: [f32; 4],
    /// The camera's forward axis (cascade selection; the eye is the frame's `ws_camera`).
    pub ws_forward: [f32; 3],
    /// Layout::Paraboloid: the (x, y) scale of the mapping.
    pub paraboloid_scale: f32,
    /// Unit-disk Poisson taps, two per element.
    pub poisson: [[f32; 4]; filter::MAX_POISSON / 2],
}

impl GpuShadowLight {
    pub fn to_gpu(projection: &LightProjection, bias: &Bias, filter: &Filter, light_size: f32, atlas: &Atlas, view: &View) -> GpuShadowLight {
        let mut g = GpuShadowLight::zeroed();
        let paraboloid = projection.layout == Layout::Paraboloid;
        for (i, face) in projection.faces.iter().enumerate() {
            let texture_from_world = if paraboloid { face.clip_from_world } else { texture_from_clip() * face.clip_from_world };
            g.texture_from_world[i] = texture_from_world.to_cols_array_2d();
            // f64: warped and near-plane-heavy projections lose digits in an f32 inverse.
            g.world_from_texture[i] = texture_from_world.as_dmat4().inverse().as_mat4().to_cols_array_2d();
        }
        g.ws_position = projection.ws_position.to_array();
        g.face_layout = projection.layout as u32;
        g.normal_offset_texels = bias.normal_offset_texels;
        g.relative_bias = bias.relative;
        g.face_texels = atlas.face as f32;
        g.kernel_radius_texels = filter.kernel_radius_texels();
        g.atlas_texels = [atlas.size[0] as f32, atlas.size[1] as f32];
        g.light_size = light_size;
        g.depth_per_metre = if projection.perspective { projection.inverse_far() } else { 1.0 / projection.depth_extent };
        g.depth_plane = projection.depth_plane.to_array();
        g.perspective = projection.perspective as u32;
        g.atlas_columns = atlas.columns;
        g.face_count = projection.faces.len() as u32;
        g.cascade_blend = CASCADE_BLEND;
        g.cascade_ends = projection.cascade_ends;
        g.ws_forward = view.ws_forward.to_array();
        g.paraboloid_scale = projection.paraboloid_scale;
        for (i, tap) in filter::poisson_disk(filter::MAX_POISSON).iter().enumerate() {
            g.poisson[i / 2][2 * (i % 2)..2 * (i % 2) + 2].copy_from_slice(&tap.to_array());
        }
        g
    }
}

/// `Caster` in caster.wgsl and moments.wgsl: one face's projection and, for the moments'
/// linear depth and paraboloids, the light.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuCaster {
    /// Paraboloid faces: light_from_world.
    pub clip_from_world: [[f32; 4]; 4],
    pub ws_light: [f32; 3],
    /// 1 / far for perspective faces, 0 for directional ones.
    pub inverse_far: f32,
    /// Directional: depth in [0, 1] along the light is `dot(depth_plane, (p, 1))`.
    pub depth_plane: [f32; 4],
    /// One-sided flat area lights: the emitter's plane (n, −n · centre), behind which nothing
    /// casts; zero otherwise (read by paraboloids; cube maps leave those triangles out of their
    /// index buffer instead).
    pub ws_emitter_plane: [f32; 4],
    /// The paraboloid's (x, y) scale.
    pub paraboloid_scale: f32,
    pub _pad: [f32; 3],
}

impl GpuCaster {
    pub fn to_gpu(face: &Face, projection: &LightProjection, ws_emitter_plane: Vec4) -> GpuCaster {
        GpuCaster {
            clip_from_world: face.clip_from_world.to_cols_array_2d(),
            ws_light: projection.ws_position.to_array(),
            inverse_far: projection.inverse_far(),
            // Directional: depth along the light in [0, 1] over the scene.
            depth_plane: (projection.depth_plane / projection.depth_extent.max(1e-6)).to_array(),
            ws_emitter_plane: ws_emitter_plane.to_array(),
            paraboloid_scale: projection.paraboloid_scale,
            _pad: [0.0; 3],
        }
    }
}

/// The constants lookup.wgsl and moments.wgsl share with Rust: the filters' codes
/// (`FILTER_*`), the layouts' (`LAYOUT_*`), the moments' kinds (`MOMENTS_*`), `MAX_POISSON`
/// and `ESM_C`.
pub fn shared_constants() -> String {
    let layouts = [("LAYOUT_SINGLE", Layout::Single), ("LAYOUT_CUBE", Layout::Cube), ("LAYOUT_CASCADES", Layout::Cascades), ("LAYOUT_PARABOLOID", Layout::Paraboloid)];
    let mut values: Vec<(&str, Value)> = layouts.iter().map(|&(name, layout)| (name, Value::U32(layout as u32))).collect();
    values.extend([
        ("MOMENTS_VSM", Value::U32(MomentsKind::Vsm as u32)),
        ("MOMENTS_ESM", Value::U32(MomentsKind::Esm as u32)),
        ("MAX_POISSON", Value::U32(filter::MAX_POISSON as u32)),
        ("ESM_C", Value::F32(ESM_C)),
    ]);
    [crate::shaders::choice_constants::<FilterKind>("FILTER"), wgsl::constants(&values)].concat()
}
