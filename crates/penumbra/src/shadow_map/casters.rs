//! What each light's caster pass draws: every mesh but the light's own emitter, minus what lies
//! behind a one-sided flat emitter, from the scene's buffers, an index buffer of its own, or
//! (paraboloids) a tessellation of its own; and the pass itself, one viewport per face.

use super::atlas::Atlas;
use super::gpu::GpuCaster;
use super::light_space::LightProjection;
use super::pipelines::Casters;
use super::tessellate;
use crate::gpu_scene::GpuScene;
use glam::{Vec3, Vec4};
use penumbra_gpu::layout;
use penumbra_gpu::wgpu;
use penumbra_scene::{AreaShape, LightKind, Scene};
use std::ops::Range;

/// A one-sided flat emitter's plane (n, −n · centre), n the side it emits toward; zero for
/// every other light. Nothing behind it can shadow a point it lights (a segment from the front
/// to the plane stays in front), so the caster passes drop it: otherwise a ceiling just above
/// the light's centre fills the paraboloid's margin past the rim and the cube's side faces,
/// where PCSS's wide blocker search finds it (cornell's PCSS: 0.39 % misclassified with the
/// ceiling and none without it for the paraboloid, S_l RMSE 0.098 → 0.04 for the cube).
pub fn emitter_plane(kind: &LightKind) -> Vec4 {
    let LightKind::Area(area) = kind else { return Vec4::ZERO };
    let (centre, normal) = match area.shape {
        AreaShape::Rect { center, u_half, v_half } => (center, u_half.cross(v_half).normalize()),
        AreaShape::Disk { center, normal, .. } => (center, normal),
        AreaShape::Sphere { .. } | AreaShape::Mesh => return Vec4::ZERO,
    };
    if area.two_sided { Vec4::ZERO } else { normal.extend(-normal.dot(centre)) }
}

/// Whether triangle `t` of `ws_positions` can cast for a light with `emitter_plane`: not
/// wholly behind it (always, for a zero plane).
pub fn can_cast(ws_emitter_plane: Vec4, ws_positions: &[Vec3], t: &[u32; 3]) -> bool {
    !t.iter().all(|&v| ws_emitter_plane.dot(ws_positions[v as usize].extend(1.0)) < 0.0)
}

/// The index ranges of the scene's index buffer that cast: every mesh but `excluded`,
/// adjacent ranges merged.
pub(crate) fn caster_ranges(gpu_scene: &GpuScene, excluded: Option<usize>) -> Vec<Range<u32>> {
    let mut ranges: Vec<Range<u32>> = Vec::new();
    let mut draws: Vec<Range<u32>> =
        gpu_scene.mesh_indices.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(_, d)| d.indices.clone()).collect();
    draws.sort_by_key(|r| r.start);
    for r in draws.into_iter().filter(|r| !r.is_empty()) {
        match ranges.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ => ranges.push(r),
        }
    }
    ranges
}

/// Indices into the scene's vertex buffer of every triangle of every mesh but `excluded` that
/// is not wholly behind `ws_emitter_plane`.
fn indices_in_front(scene: &Scene, gpu_scene: &GpuScene, excluded: Option<usize>, ws_emitter_plane: Vec4) -> Vec<u32> {
    let mut out = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded) {
        let base = gpu_scene.mesh_first_vertex[i];
        let casting = mesh.triangles.iter().filter(|t| can_cast(ws_emitter_plane, &mesh.ws_positions, t));
        out.extend(casting.flat_map(|t| t.map(|v| base + v)));
    }
    out
}

/// A paraboloid light's casters, tessellated for it (tessellate.rs): position-only vertices.
struct TessellatedCasters {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
}

/// What one light's caster pass draws.
enum Geometry {
    /// Ranges of the scene's index buffer.
    Scene(Vec<Range<u32>>),
    /// Cube maps of one-sided flat area lights: the scene's triangles in front of the emitter,
    /// an index buffer into the scene's vertices.
    InFront { indices: wgpu::Buffer, count: u32 },
    /// Paraboloids: their own tessellated casters.
    Tessellated { casters: TessellatedCasters, count: u32 },
}

/// One light's caster pass: its faces (atlas origin and caster bind group) and geometry.
pub struct LightCasters {
    faces: Vec<([u32; 2], wgpu::BindGroup)>,
    geometry: Geometry,
}

impl LightCasters {
    /// `paraboloid`: the light's faces are paraboloids (`projection.layout`), whose casters are
    /// tessellated for a map of `size` texels.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        scene: &Scene,
        gpu_scene: &GpuScene,
        light: &penumbra_scene::Light,
        projection: &LightProjection,
        paraboloid: bool,
        caster_layout: &wgpu::BindGroupLayout,
        atlas: &Atlas,
    ) -> LightCasters {
        let ws_emitter_plane = emitter_plane(&light.kind);
        let faces = projection
            .faces
            .iter()
            .enumerate()
            .map(|(i, face)| {
                let buffer = penumbra_gpu::uniform_buffer(device, "shadow_map face", &GpuCaster::to_gpu(face, projection, ws_emitter_plane));
                (atlas.origin(i), layout::bind_group(device, "shadow_map caster", caster_layout, &[buffer.as_entire_binding()]))
            })
            .collect();
        let excluded = light.emitter_mesh();
        let geometry = if paraboloid {
            let meshes = scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(_, m)| (m.ws_positions.as_slice(), m.triangles.as_slice()));
            let max_angle = tessellate::max_edge_angle(atlas.face, projection.paraboloid_scale);
            let t = tessellate::tessellate(meshes, projection.ws_position, ws_emitter_plane, max_angle);
            let casters = TessellatedCasters {
                vertices: penumbra_gpu::buffer_init(device, "shadow_map paraboloid casters", &t.ws_positions, wgpu::BufferUsages::VERTEX),
                indices: penumbra_gpu::buffer_init(device, "shadow_map paraboloid caster indices", &t.indices, wgpu::BufferUsages::INDEX),
            };
            Geometry::Tessellated { casters, count: t.indices.len() as u32 }
        } else if ws_emitter_plane != Vec4::ZERO {
            let indices = indices_in_front(scene, gpu_scene, excluded, ws_emitter_plane);
            let buffer = penumbra_gpu::buffer_init(device, "shadow_map casters in front of the emitter", &indices, wgpu::BufferUsages::INDEX);
            Geometry::InFront { indices: buffer, count: indices.len() as u32 }
        } else {
            Geometry::Scene(caster_ranges(gpu_scene, excluded))
        };
        LightCasters { faces, geometry }
    }

    /// The caster pass: depth (and, for VSM and ESM, `moments`) of every face into the atlas.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        gpu_scene: &GpuScene,
        atlas_view: &wgpu::TextureView,
        face_texels: u32,
        pipelines: &Casters,
        moments: Option<wgpu::RenderPassColorAttachment<'_>>,
        stamps: Option<penumbra_gpu::PassTimestamps<'_>>,
    ) {
        let colour: Vec<_> = moments.into_iter().map(Some).collect();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_map casters"),
            color_attachments: &colour,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: atlas_view,
                // reversed-Z: clear to the far plane
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let (vertices, indices, draws) = match &self.geometry {
            Geometry::Scene(ranges) => (&gpu_scene.vertices, &gpu_scene.indices, ranges.clone()),
            Geometry::InFront { indices, count } => (&gpu_scene.vertices, indices, vec![0..*count]),
            Geometry::Tessellated { casters, count } => (&casters.vertices, &casters.indices, vec![0..*count]),
        };
        pass.set_pipeline(pipelines.get(matches!(self.geometry, Geometry::Tessellated { .. })));
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        let s = face_texels;
        for ([x, y], group) in &self.faces {
            pass.set_viewport(*x as f32, *y as f32, s as f32, s as f32, 0.0, 1.0);
            pass.set_scissor_rect(*x, *y, s, s);
            pass.set_bind_group(2, group, &[]);
            for range in &draws {
                pass.draw_indexed(range.clone(), 0, 0..1);
            }
        }
    }
}
