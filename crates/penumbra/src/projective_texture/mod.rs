//! Technique `projective_texture`: projective texture shadows (Segal, Korobkin, van Widenfelt,
//! Foran & Haeberli 92, "Fast shadows and lighting effects using texture mapping").
//!
//! Per light, the occluders are rendered from the light into a `size`² shadow texture (an
//! orthographic view for a directional light, a perspective one for the others), and a
//! full-screen pass projects it onto the receivers through the light's projection and Segal's
//! bias matrix, filtered (nearest or bilinear, optionally box-blurred for a soft edge).
//!
//! Occluder/receiver split: every object casts onto every other object but not onto itself.
//! The texture is light-wide and holds the id of the mesh nearest the light per texel (a
//! depth-tested render); a receiver pixel is shadowed where the texel holds another mesh's id
//! (its own id comes from a camera id pass). One render per light serves every receiver, where
//! per-object textures would cost one render and one texture per object; and keeping only the
//! nearest mesh means an object never shadows what lies between it and the light (no
//! anti-shadows from behind the receiver), which a coverage texture without depth cannot know.
//! Ids do not interpolate, so the filter weighs each texel's occlusion test, like PCF.
//! Receivers behind the light (q ≤ 0, back-projection) and outside the texture are lit.
//!
//! Limitations: no self-shadowing (a mesh's own concavities stay lit), silhouette texels of a
//! nearer object shadow the receiver pixels next to them (about a texel wide), and a point
//! light sees only [`light_frustum::MAX_HALF_ANGLE`] around the mean direction to the scene
//! (the usual use is a light above the scene). Area lights are a point light at their centre.
//! Cost per light: one render of the scene at `size`², one full-screen pass with
//! (2·blur + 1)² × 4 texel reads per pixel.

pub mod light_frustum;
mod pipelines;

use crate::Error;
use crate::params::{ParamDesc, ParamKind, Params};
use crate::planar_projection::shadow_matrix::homogeneous_light;
use crate::technique::{FrameContext, Technique, TechniqueDesc, TechniqueSetup};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use penumbra_gpu::wgpu::{self, util::DeviceExt};
use penumbra_scene::{Bounds, Light, LightKind, Scene};
use pipelines::{ID_DEPTH_FORMAT, ID_FORMAT, Layouts, Pipelines};

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "projective_texture",
    description: "Projective texture shadows (Segal et al. 92): occluder ids from the light projected onto the other objects; no self-shadowing",
    params: &[
        ParamDesc { key: "size", kind: ParamKind::Int { min: 16, max: 8192 }, default: "1024", doc: "shadow texture side in texels" },
        ParamDesc {
            key: "filter",
            kind: ParamKind::Choice(&["nearest", "bilinear"]),
            default: "bilinear",
            doc: "nearest texel, or the bilinear weights of the four nearest texels' occlusion",
        },
        ParamDesc {
            key: "blur",
            kind: ParamKind::Int { min: 0, max: 8 },
            default: "0",
            doc: "box blur radius in texels over the projected shadow, for a soft edge ((2·blur+1)² filtered taps)",
        },
    ],
    debug_aovs: &[],
    construct: |params, setup| Ok(Box::new(ProjectiveTexture::new(params, setup)?)),
};

pub fn source() -> String {
    crate::shaders::screen_space_source(include_str!("projective_texture.wgsl"))
}

/// One light's projection, `LightProjection` in projective_texture.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuLightProjection {
    pub clip_from_world: [[f32; 4]; 4],
    pub texture_from_world: [[f32; 4]; 4],
    pub params: [f32; 4],
}

impl GpuLightProjection {
    pub fn to_gpu(clip_from_world: Mat4, size: u32) -> GpuLightProjection {
        GpuLightProjection {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            texture_from_world: (light_frustum::texture_from_clip() * clip_from_world).to_cols_array_2d(),
            params: [size as f32, 0.0, 0.0, 0.0],
        }
    }
}

/// An area light's own emitter mesh, which casts nothing onto what it lights.
fn own_emitter(light: &Light) -> Option<usize> {
    match &light.kind {
        LightKind::Area(area) => Some(area.mesh),
        _ => None,
    }
}

/// The light's view of the scene, from the corners of every mesh's bounds but its own emitter.
fn light_clip_from_world(scene: &Scene, light: &Light) -> Option<Mat4> {
    let emitter = own_emitter(light);
    let mut corners = Vec::new();
    for mesh in scene.meshes.iter().enumerate().filter(|(m, _)| Some(*m) != emitter).map(|(_, mesh)| mesh) {
        let mut b = Bounds::EMPTY;
        mesh.ws_positions.iter().for_each(|&p| b.grow(p));
        corners.extend(
            (0..8).map(|i| Vec3::new([b.min.x, b.max.x][i & 1], [b.min.y, b.max.y][(i >> 1) & 1], [b.min.z, b.max.z][(i >> 2) & 1])),
        );
    }
    let ws_light = homogeneous_light(light, scene);
    if ws_light.w == 0.0 {
        Some(light_frustum::directional_clip_from_world(-ws_light.truncate(), &corners))
    } else {
        light_frustum::positional_clip_from_world(ws_light.truncate(), &corners)
    }
}

fn texture(device: &wgpu::Device, label: &str, width: u32, height: u32, format: wgpu::TextureFormat) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

/// An id render target and its depth buffer.
struct IdTarget {
    ids: wgpu::TextureView,
    depth: wgpu::TextureView,
}

impl IdTarget {
    fn new(device: &wgpu::Device, label: &str, width: u32, height: u32) -> IdTarget {
        IdTarget { ids: texture(device, label, width, height, ID_FORMAT), depth: texture(device, label, width, height, ID_DEPTH_FORMAT) }
    }
}

/// One light's resources: its projection and the bind groups of its two passes.
struct LightView {
    /// Group 2 of the light's id render (its clip_from_world).
    render_group: wgpu::BindGroup,
    /// Group 2 of the projection pass (projection, shadow texture, camera ids).
    lookup_group: wgpu::BindGroup,
    /// Its area light's emitter mesh, which casts nothing.
    emitter: Option<usize>,
}

struct ProjectiveTexture<'a> {
    gpu_scene: &'a crate::gpu_scene::GpuScene,
    pipelines: Pipelines,
    camera_group: wgpu::BindGroup,
    camera_ids: IdTarget,
    shadow: IdTarget,
    /// Per scene light.
    lights: Vec<LightView>,
}

impl<'a> ProjectiveTexture<'a> {
    fn new(params: &Params, setup: &TechniqueSetup<'a>) -> Result<ProjectiveTexture<'a>, Error> {
        let (device, scene) = (&setup.gpu.device, setup.scene);
        let size = params.int("size") as u32;
        let max = device.limits().max_texture_dimension_2d;
        if size > max {
            return Err(Error::Invalid(format!("projective_texture: size={size} exceeds this device's {max}-texel textures")));
        }
        let filter = if params.choice("filter") == "nearest" { 0.0 } else { 1.0 };
        let constants = [("FILTER", filter), ("BLUR", params.int("blur") as f64)];
        let layouts = Layouts::new(device);
        let b = setup.bindings;
        let pipelines = Pipelines::new(device, &source(), &layouts, [&b.frame_layout, &b.light_layout], &constants);
        let uniform = |label, contents: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::UNIFORM,
            })
        };
        let ids_group = |buffer: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("projective_texture id view"),
                layout: &layouts.ids,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
            })
        };
        let camera = uniform("projective_texture camera", bytemuck::bytes_of(&setup.view.clip_from_world.to_cols_array()));
        let camera_ids = IdTarget::new(device, "projective_texture camera ids", setup.settings.width, setup.settings.height);
        let shadow = IdTarget::new(device, "projective_texture shadow texture", size, size);
        let lights = scene
            .lights
            .iter()
            .enumerate()
            .map(|(l, light)| {
                let clip_from_world = light_clip_from_world(scene, light)
                    .ok_or_else(|| Error::Invalid(format!("projective_texture: light {l} has no geometry in front of it")))?;
                let buffer = uniform("projective_texture light", bytemuck::bytes_of(&GpuLightProjection::to_gpu(clip_from_world, size)));
                let lookup_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("projective_texture lookup"),
                    layout: &layouts.lookup,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 1, resource: buffer.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&shadow.ids) },
                        wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&camera_ids.ids) },
                    ],
                });
                Ok(LightView { render_group: ids_group(&buffer), lookup_group, emitter: own_emitter(light) })
            })
            .collect::<Result<_, Error>>()?;
        Ok(ProjectiveTexture { gpu_scene: setup.gpu_scene, pipelines, camera_group: ids_group(&camera), camera_ids, shadow, lights })
    }

    /// Draws every mesh but `skip` into `target` with its id, culling back faces of single-sided
    /// meshes when `per_mesh_cull` (as the G-buffer does) and drawing both faces otherwise.
    fn draw_ids(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &IdTarget,
        group: &wgpu::BindGroup,
        skip: Option<usize>,
        per_mesh_cull: bool,
        stamps: Option<penumbra_gpu::PassTimestamps<'_>>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("projective_texture ids"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.ids,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth,
                // reversed-Z: clear to the far plane
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(2, group, &[]);
        pass.set_vertex_buffer(0, self.gpu_scene.vertices.slice(..));
        pass.set_index_buffer(self.gpu_scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (m, draw) in self.gpu_scene.mesh_indices.iter().enumerate() {
            if Some(m) == skip || draw.indices.is_empty() {
                continue;
            }
            let unculled = !per_mesh_cull || draw.double_sided;
            pass.set_pipeline(&self.pipelines.ids[unculled as usize]);
            let id = m as u32 + 1;
            pass.draw_indexed(draw.indices.clone(), 0, id..id + 1);
        }
    }
}

impl Technique for ProjectiveTexture<'_> {
    fn begin_frame(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        if ctx.scene.lights.is_empty() {
            return Ok(());
        }
        ctx.profiler.gpu_pass(ctx.gpu, "projective_texture/ids", |encoder, stamps| {
            self.draw_ids(encoder, &self.camera_ids, &self.camera_group, None, true, stamps)
        })?;
        Ok(())
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let target = &ctx.targets.visibility_layers[light_index];
        let view = &self.lights[light_index];
        ctx.profiler.gpu_pass(ctx.gpu, &format!("projective_texture/texture/light{light_index}"), |encoder, stamps| {
            self.draw_ids(encoder, &self.shadow, &view.render_group, view.emitter, false, stamps)
        })?;
        let groups = [&ctx.bindings.frame_group, &ctx.bindings.light_groups[light_index], &view.lookup_group];
        ctx.profiler.gpu_pass(ctx.gpu, &format!("projective_texture/project/light{light_index}"), |encoder, stamps| {
            crate::frame::draw_fullscreen(encoder, "projective_texture project", target, &self.pipelines.lookup, &groups, stamps)
        })?;
        Ok(())
    }
}
