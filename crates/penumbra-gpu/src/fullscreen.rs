//! Full-screen passes: one triangle over the target, a fragment shader per pixel. The shape
//! of every screen-space pass (lookups, resolves, blurs, shading).

use crate::PassTimestamps;

/// `vs_fullscreen`: a triangle covering the target, without a vertex buffer. Compose it into
/// every module a [`fullscreen_pipeline`] is built from.
pub const FULLSCREEN_WGSL: &str = include_str!("fullscreen.wgsl");

/// What a full-screen pipeline is made of: `FULLSCREEN_WGSL`'s vertex stage, the fragment
/// entry point `fragment` of `module`, bind groups 0.. as `groups`, one colour target per
/// element of `targets`, and the WGSL `override` constants that pick the pass's variant.
pub struct Fullscreen<'a> {
    pub label: &'a str,
    pub module: &'a wgpu::ShaderModule,
    pub fragment: &'a str,
    pub groups: &'a [Option<&'a wgpu::BindGroupLayout>],
    pub targets: &'a [Option<wgpu::ColorTargetState>],
    pub constants: &'a [(&'a str, f64)],
}

pub fn fullscreen_pipeline(device: &wgpu::Device, pass: &Fullscreen<'_>) -> wgpu::RenderPipeline {
    let layout = crate::layout::pipeline_layout(device, pass.label, pass.groups);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(pass.label),
        layout: Some(&layout),
        vertex: wgpu::VertexState { module: pass.module, entry_point: Some("vs_fullscreen"), compilation_options: Default::default(), buffers: &[] },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: pass.module,
            entry_point: Some(pass.fragment),
            compilation_options: wgpu::PipelineCompilationOptions { constants: pass.constants, ..Default::default() },
            targets: pass.targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A WGSL module from composed source.
pub fn shader_module(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(label), source: wgpu::ShaderSource::Wgsl(source.into()) })
}

/// A render pass with one colour target cleared to `clear` and stored, no depth, timed by
/// `timestamps` when given.
pub fn color_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    target: &wgpu::TextureView,
    clear: wgpu::Color,
    timestamps: Option<PassTimestamps<'_>>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(color_attachment(target, wgpu::LoadOp::Clear(clear)))],
        depth_stencil_attachment: None,
        timestamp_writes: timestamps.as_ref().map(|t| t.render()),
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// A colour attachment loaded (or cleared) by `load` and stored.
pub fn color_attachment(target: &wgpu::TextureView, load: wgpu::LoadOp<wgpu::Color>) -> wgpu::RenderPassColorAttachment<'_> {
    wgpu::RenderPassColorAttachment { view: target, depth_slice: None, resolve_target: None, ops: wgpu::Operations { load, store: wgpu::StoreOp::Store } }
}

/// Draws the full-screen triangle into `target` (cleared to black first) with `pipeline`,
/// binding `groups` at 0, 1, … (`None` leaves a group unbound).
pub fn draw_fullscreen(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    target: &wgpu::TextureView,
    pipeline: &wgpu::RenderPipeline,
    groups: &[Option<&wgpu::BindGroup>],
    timestamps: Option<PassTimestamps<'_>>,
) {
    let mut pass = color_pass(encoder, label, target, wgpu::Color::BLACK, timestamps);
    pass.set_pipeline(pipeline);
    for (i, group) in groups.iter().enumerate() {
        if let Some(group) = group {
            pass.set_bind_group(i as u32, *group, &[]);
        }
    }
    pass.draw(0..3, 0..1);
}
