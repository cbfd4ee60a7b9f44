//! Technique `planar_projection`: planar projection shadows (Blinn 88, "Me and my (fake)
//! shadow"), stencil-clipped as in Kilgard's "Improving shadows and reflections via the stencil
//! buffer" (NVIDIA 1999).
//!
//! Per frame: one depth pre-pass of every mesh from the camera (Depth24PlusStencil8 of its
//! own). Per light, one pass into S_l: the lit term on every pixel; then, per batch of up to
//! 255 receivers, each receiver's visible pixels are marked with its id in the stencil (an
//! equal-depth redraw of its triangles) and every occluder mesh is drawn through the
//! receiver's shadow matrix with the stencil test `== id`, writing S_l = 0 and zeroing the
//! stencil, so the shadow is clipped to the receiver polygon (not the infinite plane) and each
//! pixel is written once. Anti-shadows (occluder points behind the plane or beyond the light)
//! are discarded per fragment. Cost per light: Σ over receivers of the triangles of the
//! meshes in front of it, plus one full-screen pass.
//!
//! Limitations, by construction: only the planar receivers found (see [`receivers`]) get
//! shadows, so S_l = 1 on every curved surface the light faces (spheres, scanned meshes),
//! including where such an object shadows itself (a sphere's terminator, a bunny's ears); a
//! comparison with the reference counts those pixels as false-lit. (A mesh's own planar faces
//! do receive the shadow of the rest of it.) Area lights are treated as a point light at their
//! centre: hard shadows.

mod pipelines;
pub mod plan;
pub mod receivers;
pub mod shadow_matrix;

use crate::Error;
use crate::frame::uniform_entry;
use crate::params::{ParamDesc, ParamKind, Params};
use crate::technique::{FrameContext, Technique, TechniqueDesc, TechniqueSetup};
use penumbra_gpu::wgpu::{self, util::DeviceExt};
use pipelines::{DEPTH_STENCIL_FORMAT, Pipelines};
use plan::{GpuPlanarProjection, ReceiverDraw};
use receivers::{ReceiverSettings, Selection};
use std::ops::Range;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "planar_projection",
    description: "Planar projection shadows (Blinn 88), stencil-clipped to each planar receiver; S_l = 1 on non-planar surfaces",
    params: &[
        ParamDesc {
            key: "receivers",
            kind: ParamKind::Text,
            default: "auto",
            doc: "auto: every planar surface of every mesh; or a comma list of mesh names (e.g. ground,wall) whose planar surfaces receive",
        },
        ParamDesc {
            key: "angle_tolerance",
            kind: ParamKind::Float { min: 0.0, max: 10.0 },
            default: "0.5",
            doc: "degrees between triangle normals that still count as one plane",
        },
        ParamDesc {
            key: "min_fraction",
            kind: ParamKind::Float { min: 0.0, max: 1.0 },
            default: "0.05",
            doc: "smallest receiver, as a fraction of its mesh's area (drops the facets of curved surfaces)",
        },
    ],
    debug_aovs: &[],
    construct: |params, setup| Ok(Box::new(PlanarProjection::new(params, setup)?)),
};

pub fn source() -> String {
    crate::shaders::screen_space_source(include_str!("planar_projection.wgsl"))
}

struct PlanarProjection<'a> {
    gpu_scene: &'a crate::gpu_scene::GpuScene,
    pipelines: Pipelines,
    group: wgpu::BindGroup,
    depth_stencil: wgpu::TextureView,
    receiver_indices: wgpu::Buffer,
    /// Per light, its receivers in stencil batches.
    lights: Vec<Vec<Vec<ReceiverDraw>>>,
}

/// A buffer holding `data`, never empty (wgpu forbids zero-sized bindings).
fn buffer<T: bytemuck::Pod>(device: &wgpu::Device, label: &str, data: &[T], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let bytes: &[u8] = bytemuck::cast_slice(data);
    let padding = vec![0u8; std::mem::size_of::<T>().max(16)];
    let contents = if bytes.is_empty() { &padding[..] } else { bytes };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
}

/// Every receiver's triangles with absolute vertex numbers (GpuScene::upload appends the meshes'
/// vertices in scene order), and each receiver's range in that list.
fn receiver_indices(scene: &penumbra_scene::Scene, receivers: &[receivers::Receiver]) -> (Vec<u32>, Vec<Range<u32>>) {
    let mut first_vertex = Vec::with_capacity(scene.meshes.len());
    scene.meshes.iter().fold(0u32, |base, m| {
        first_vertex.push(base);
        base + m.ws_positions.len() as u32
    });
    let mut indices: Vec<u32> = Vec::new();
    let ranges = receivers
        .iter()
        .map(|r| {
            let start = indices.len() as u32;
            let mesh = &scene.meshes[r.mesh];
            indices.extend(r.triangles.iter().flat_map(|&t| mesh.triangles[t as usize].map(|i| first_vertex[r.mesh] + i)));
            start..indices.len() as u32
        })
        .collect();
    (indices, ranges)
}

impl<'a> PlanarProjection<'a> {
    fn new(params: &Params, setup: &TechniqueSetup<'a>) -> Result<PlanarProjection<'a>, Error> {
        let (device, scene) = (&setup.gpu.device, setup.scene);
        let settings = ReceiverSettings {
            angle_tolerance: (params.float("angle_tolerance") as f32).to_radians(),
            min_fraction: params.float("min_fraction") as f32,
        };
        let found = receivers::find_receivers(scene, &Selection::parse(params.text("receivers")), &settings).map_err(Error::Invalid)?;
        let (indices, ranges) = receiver_indices(scene, &found);
        let plan = plan::plan(scene, setup.gpu_scene, setup.view, &found, &ranges);
        log::info!("planar_projection: {} receivers, {} (light, receiver) projections", found.len(), plan.projections.len());

        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("planar_projection group 2"),
            entries: &[
                wgpu::BindGroupLayoutEntry { visibility: wgpu::ShaderStages::VERTEX, ..uniform_entry(0) },
                wgpu::BindGroupLayoutEntry {
                    visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                    ..crate::frame::storage_entry(1)
                },
            ],
        });
        let camera = buffer(device, "planar_projection camera", &[setup.view.clip_from_world.to_cols_array()], wgpu::BufferUsages::UNIFORM);
        let projections: &[GpuPlanarProjection] = &plan.projections;
        let projections = buffer(device, "planar_projection projections", projections, wgpu::BufferUsages::STORAGE);
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("planar_projection group 2"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: camera.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: projections.as_entire_binding() },
            ],
        });
        let b = setup.bindings;
        let pipelines = Pipelines::new(device, &source(), [&b.frame_layout, &b.light_layout, &layout]);
        let depth_stencil = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("planar_projection depth-stencil"),
                size: wgpu::Extent3d { width: setup.settings.width, height: setup.settings.height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_STENCIL_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default());
        Ok(PlanarProjection {
            gpu_scene: setup.gpu_scene,
            pipelines,
            group,
            depth_stencil,
            receiver_indices: buffer(device, "planar_projection receivers", &indices, wgpu::BufferUsages::INDEX),
            lights: plan.lights,
        })
    }

    fn depth_stencil_attachment(&self, depth: wgpu::LoadOp<f32>) -> wgpu::RenderPassDepthStencilAttachment<'_> {
        wgpu::RenderPassDepthStencilAttachment {
            view: &self.depth_stencil,
            depth_ops: Some(wgpu::Operations { load: depth, store: wgpu::StoreOp::Store }),
            stencil_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Discard }),
        }
    }

    /// Receiver marking and projected occluders of one stencil batch.
    fn draw_batch(&self, pass: &mut wgpu::RenderPass<'_>, batch: &[ReceiverDraw]) {
        pass.set_index_buffer(self.receiver_indices.slice(..), wgpu::IndexFormat::Uint32);
        for draw in batch {
            pass.set_pipeline(&self.pipelines.mark[draw.double_sided as usize]);
            pass.set_stencil_reference(draw.stencil);
            pass.draw_indexed(draw.receiver_indices.clone(), 0, 0..1);
        }
        pass.set_index_buffer(self.gpu_scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.set_pipeline(&self.pipelines.project);
        for draw in batch {
            pass.set_stencil_reference(draw.stencil);
            for occluder in &draw.occluders {
                pass.draw_indexed(occluder.clone(), 0, draw.projection..draw.projection + 1);
            }
        }
    }
}

impl Technique for PlanarProjection<'_> {
    fn begin_frame(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        if ctx.scene.lights.is_empty() {
            return Ok(());
        }
        let scene = self.gpu_scene;
        ctx.profiler.gpu_pass(ctx.gpu, "planar_projection/depth", |encoder, stamps| {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("planar_projection depth"),
                color_attachments: &[],
                // reversed-Z: clear to the far plane
                depth_stencil_attachment: Some(self.depth_stencil_attachment(wgpu::LoadOp::Clear(0.0))),
                timestamp_writes: stamps.as_ref().map(|t| t.render()),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(2, &self.group, &[]);
            pass.set_vertex_buffer(0, scene.vertices.slice(..));
            pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
            for (pipeline, range) in self.pipelines.prepass.iter().zip([&scene.single_sided, &scene.double_sided]) {
                if !range.is_empty() {
                    pass.set_pipeline(pipeline);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                }
            }
        })?;
        Ok(())
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let label = format!("planar_projection/shadow/light{light_index}");
        let target = &ctx.targets.visibility_layers[light_index];
        let groups = [&ctx.bindings.frame_group, &ctx.bindings.light_groups[light_index], &self.group];
        ctx.profiler.gpu_pass(ctx.gpu, &label, |encoder, stamps| {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("planar_projection shadow"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(self.depth_stencil_attachment(wgpu::LoadOp::Load)),
                timestamp_writes: stamps.as_ref().map(|t| t.render()),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            for (i, group) in groups.into_iter().enumerate() {
                pass.set_bind_group(i as u32, group, &[]);
            }
            pass.set_pipeline(&self.pipelines.base);
            pass.draw(0..3, 0..1);
            pass.set_vertex_buffer(0, self.gpu_scene.vertices.slice(..));
            for (b, batch) in self.lights[light_index].iter().enumerate() {
                if b > 0 {
                    pass.set_pipeline(&self.pipelines.stencil_reset);
                    pass.draw(0..3, 0..1);
                }
                self.draw_batch(&mut pass, batch);
            }
        })?;
        Ok(())
    }
}
