//! The render passes of the technique: the volumes counted in the stencil of the frame's
//! camera depth-stencil, and S_l resolved from the count.

use super::Far;
use crate::Error;
use crate::frame::{CameraDepthStencil, Terminator, visibility_pipeline};
use bytemuck::{Pod, Zeroable};
use crate::technique::FrameResources;
use penumbra_gpu::PassTimestamps;
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;

pub fn volume_source() -> String {
    crate::shaders::camera_source(include_str!("volume.wgsl"))
}

/// The volume pass with `--terminator offset`: also the G-buffer (group 0) and
/// `fs_volume_offset`, which moves each fragment's depth by the pixel's shadow offset.
pub fn volume_offset_source() -> String {
    let shared = crate::shaders::shared_constants();
    [shared.as_str(), crate::shaders::FRAME_UNIFORM, crate::shaders::FRAME, include_str!("volume.wgsl"), include_str!("volume_offset.wgsl")].join("\n")
}

pub fn resolve_source() -> String {
    crate::shaders::screen_space_source(include_str!("resolve.wgsl"))
}

/// How the volume triangles of one light are drawn: vertex ranges of the stream (CPU
/// extraction) or the two indirect draws the compute pass wrote (GPU extraction).
pub enum VolumeDraws<'a> {
    Direct { zpass: std::ops::Range<u32>, zfail: std::ops::Range<u32> },
    Indirect(&'a wgpu::Buffer),
}

impl VolumeDraws<'_> {
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>, zpass: &wgpu::RenderPipeline, zfail: &wgpu::RenderPipeline) {
        match self {
            VolumeDraws::Direct { zpass: p, zfail: f } => {
                for (pipeline, range) in [(zpass, p), (zfail, f)] {
                    if !range.is_empty() {
                        pass.set_pipeline(pipeline);
                        pass.draw(range.clone(), 0..1);
                    }
                }
            }
            VolumeDraws::Indirect(args) => {
                pass.set_pipeline(zpass);
                pass.draw_indirect(args, 0);
                pass.set_pipeline(zfail);
                pass.draw_indirect(args, 16);
            }
        }
    }
}

pub struct Passes {
    zpass: wgpu::RenderPipeline,
    zfail: wgpu::RenderPipeline,
    resolve: wgpu::RenderPipeline,
    /// Group 2 of the resolve (and the `stencil` debug AOV): the stencil aspect.
    pub resolve_layout: wgpu::BindGroupLayout,
    resolve_group: wgpu::BindGroup,
    /// A translucent set's count multiplied into S_l (`fs_transmit`), and per translucent set
    /// its group 2 (the stencil and its transmittance); none without translucent sets.
    transmit: Option<wgpu::RenderPipeline>,
    transmit_groups: Vec<wgpu::BindGroup>,
}

/// `VolumeSet` in resolve.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuVolumeSet {
    transmittance: f32,
    _pad: [f32; 3],
}

impl GpuVolumeSet {
    fn to_gpu(transmittance: f32) -> GpuVolumeSet {
        GpuVolumeSet { transmittance, _pad: [0.0; 3] }
    }
}

/// Two-sided stencil (one pass, both faces): z-pass counts faces in front of the surface
/// (front +1, back −1), z-fail those behind it (back +1, front −1); both leave the number of
/// volumes holding the surface, mod 256.
fn stencil_state(zfail: bool) -> wgpu::StencilState {
    let face = |on_entry: wgpu::StencilOperation| {
        let (pass_op, depth_fail_op) = if zfail { (wgpu::StencilOperation::Keep, on_entry) } else { (on_entry, wgpu::StencilOperation::Keep) };
        wgpu::StencilFaceState { compare: wgpu::CompareFunction::Always, fail_op: wgpu::StencilOperation::Keep, depth_fail_op, pass_op }
    };
    let (front, back) = if zfail {
        (face(wgpu::StencilOperation::DecrementWrap), face(wgpu::StencilOperation::IncrementWrap))
    } else {
        (face(wgpu::StencilOperation::IncrementWrap), face(wgpu::StencilOperation::DecrementWrap))
    };
    wgpu::StencilState { front, back, read_mask: 0xff, write_mask: 0xff }
}

/// The volume bias in units of the float depth's precision at the face.
const VOLUME_BIAS_UNITS: i32 = 16;

/// Pushes every volume face back from the camera (reversed-Z: smaller is farther) by 16 units of
/// the float depth's precision at the face, about 2·10⁻⁶ of its depth. Near the terminator a
/// lit face and the side quad of its own silhouette edge are nearly coplanar: the quad lies
/// behind the face's plane (it extends away from the light), but rounding can put it in front,
/// a false shadow on 1 or 2 pixels of each built-in scene at 192². Depth24's quantisation (its
/// unit is 2⁻²⁴ of the whole range, coarser than that at every depth reversed-Z gives a scene)
/// already resolves those ties backwards. The caps stay rejected, and shadow boundaries move
/// by a few micrometres.
fn volume_bias(format: wgpu::TextureFormat) -> wgpu::DepthBiasState {
    let constant = if format == wgpu::TextureFormat::Depth32FloatStencil8 { -VOLUME_BIAS_UNITS } else { 0 };
    wgpu::DepthBiasState { constant, slope_scale: 0.0, clamp: 0.0 }
}

/// The same bias as a fraction of a fragment's depth, for the pass that writes its own depth
/// (a float's unit at depth z is within a factor 2 of z · 2⁻²³).
fn volume_bias_relative(format: wgpu::TextureFormat) -> f64 {
    if format == wgpu::TextureFormat::Depth32FloatStencil8 { VOLUME_BIAS_UNITS as f64 * (2f64).powi(-23) } else { 0.0 }
}

impl Passes {
    /// `transmittances`: of each volume set, the opaque one's (0) first.
    pub fn new(setup: &FrameResources<'_>, depth_stencil: &CameraDepthStencil, far: Far, transmittances: &[f32]) -> Result<Passes, Error> {
        let device = &setup.gpu.device;
        let offset = setup.settings.terminator == Terminator::Offset;
        let source = if offset { volume_offset_source() } else { volume_source() };
        let module = penumbra_gpu::shader_module(device, "shadow_volume volume", &source);
        let bias_constants = [("VOLUME_BIAS_RELATIVE", volume_bias_relative(depth_stencil.format))];
        // With the terminator offset the fragment writes its own depth, bias included.
        let fragment = offset.then(|| wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_volume_offset"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &bias_constants, ..Default::default() },
            targets: &[],
        });
        let bias = if offset { wgpu::DepthBiasState::default() } else { volume_bias(depth_stencil.format) };
        // Group 0 for the frame uniform's camera transform, which the G-buffer drew through.
        let layout = layout::pipeline_layout(device, "shadow_volume volumes", &[Some(&setup.bindings.frame_layout)]);
        let stream_attributes = wgpu::vertex_attr_array![0 => Float32x4];
        let stream_vertices = wgpu::VertexBufferLayout { array_stride: 16, step_mode: wgpu::VertexStepMode::Vertex, attributes: &stream_attributes };
        let volume = |zfail| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(if zfail { "shadow_volume z-fail" } else { "shadow_volume z-pass" }),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_volume"),
                    compilation_options: Default::default(),
                    buffers: &[Some(stream_vertices.clone())],
                },
                primitive: wgpu::PrimitiveState {
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: None,
                    unclipped_depth: far == Far::Clamp,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: depth_stencil.format,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: stencil_state(zfail),
                    // A light cap copies its caster face's vertices, and the G-buffer and the cap go
                    // through the same `@invariant` camera transform, so both rasterise to the same
                    // depth and GREATER rejects the cap, keeping lit faces out of their own volume.
                    bias,
                }),
                multisample: Default::default(),
                fragment: fragment.clone(),
                multiview_mask: None,
                cache: None,
            })
        };
        let resolve_layout = layout::bind_group_layout(device, "shadow_volume stencil", &[layout::uint_texture(0, SCREEN)]);
        let stencil = || wgpu::BindingResource::TextureView(&depth_stencil.stencil_view);
        let resolve_group = layout::bind_group(device, "shadow_volume stencil", &resolve_layout, &[stencil()]);
        let transmit_layout = layout::bind_group_layout(device, "shadow_volume volume set", &[layout::uint_texture(0, SCREEN), layout::uniform(1, SCREEN)]);
        let transmit_groups: Vec<wgpu::BindGroup> = transmittances[1..]
            .iter()
            .map(|&t| {
                let uniform = penumbra_gpu::uniform_buffer(device, "shadow_volume volume set", &GpuVolumeSet::to_gpu(t));
                layout::bind_group(device, "shadow_volume volume set", &transmit_layout, &[stencil(), uniform.as_entire_binding()])
            })
            .collect();
        let transmit = (!transmit_groups.is_empty()).then(|| {
            let blend = Some(crate::alpha_casters::MULTIPLY);
            visibility_pipeline(setup, "shadow_volume transmit", &resolve_source(), "fs_transmit", Some(&transmit_layout), &[], blend)
        });
        Ok(Passes {
            zpass: volume(false),
            zfail: volume(true),
            resolve: visibility_pipeline(setup, "shadow_volume resolve", &resolve_source(), "fs_resolve", Some(&resolve_layout), &[], None),
            resolve_layout,
            resolve_group,
            transmit,
            transmit_groups,
        })
    }

    /// One light's volumes (or a chunk of them) into the stencil, cleared or loaded by
    /// `stencil`, tested against the frame's camera depth.
    #[allow(clippy::too_many_arguments)]
    pub fn record_volumes(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        depth_stencil: &CameraDepthStencil,
        frame_group: &wgpu::BindGroup,
        stream: &wgpu::Buffer,
        draws: &VolumeDraws<'_>,
        stencil: wgpu::LoadOp<u32>,
        stamps: Option<PassTimestamps<'_>>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_volume volumes"),
            color_attachments: &[],
            depth_stencil_attachment: Some(depth_stencil.attachment(stencil)),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, frame_group, &[]);
        pass.set_vertex_buffer(0, stream.slice(..));
        draws.record(&mut pass, &self.zpass, &self.zfail);
    }

    /// S_l from the stencil: groups 0 frame, 1 light, 2 the stencil. Set 0 (opaque) writes it;
    /// a translucent set multiplies it by its transmittance to the power of its count.
    pub fn record_resolve(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        frame_group: &wgpu::BindGroup,
        light_group: &wgpu::BindGroup,
        set: usize,
        stamps: Option<PassTimestamps<'_>>,
    ) {
        let (Some(transmit), Some(set_group)) = (&self.transmit, set.checked_sub(1).and_then(|k| self.transmit_groups.get(k))) else {
            let groups = [Some(frame_group), Some(light_group), Some(&self.resolve_group)];
            penumbra_gpu::draw_fullscreen(encoder, "shadow_volume resolve", output, &self.resolve, &groups, stamps);
            return;
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_volume transmit"),
            color_attachments: &[Some(penumbra_gpu::color_attachment(output, wgpu::LoadOp::Load))],
            depth_stencil_attachment: None,
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(transmit);
        for (i, group) in [frame_group, light_group, set_group].into_iter().enumerate() {
            pass.set_bind_group(i as u32, group, &[]);
        }
        pass.draw(0..3, 0..1);
    }

    pub fn resolve_group(&self) -> &wgpu::BindGroup {
        &self.resolve_group
    }
}
