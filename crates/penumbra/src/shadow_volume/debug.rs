//! Debug AOVs, rendered on request after a frame (so benchmarks never pay for them):
//! - `stencil`: the signed stencil count of the opaque casters per light (channels light0,
//!   light1, ...) and a heat map of the largest |count| over the lights in R, G, B (black 0,
//!   blue 1, green 2, yellow 3, red 4 or more; magenta where a count is negative, z-pass's
//!   failure).
//! - `volumes`: the volumes' wireframe over the frame's radiance in R, G, B (yellow where in
//!   front of the surface, dim blue where hidden; a side quad's diagonal is not drawn), and in
//!   A the volume fragments per pixel (the fill, summed over lights), which is also logged.

use super::ShadowVolume;
use crate::Error;
use crate::technique::{DebugAov, DebugImage, FrameContext};
use penumbra_gpu::layout::{self, ALL_STAGES};
use penumbra_gpu::wgpu;
use penumbra_gpu::{GpuContext, read_f32_layer};

pub fn source() -> String {
    crate::shaders::camera_source(include_str!("debug.wgsl"))
}

pub const AOVS: &[DebugAov] = &[
    DebugAov { name: "stencil", doc: "shadow-volume count per light (channels lightN) and its heat map in R, G, B" },
    DebugAov { name: "volumes", doc: "shadow-volume wireframe over the radiance in R, G, B; volume fragments per pixel in A" },
];

const WIRE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

fn texture(gpu: &GpuContext, label: &str, width: u32, height: u32, format: wgpu::TextureFormat) -> wgpu::Texture {
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
    penumbra_gpu::texture_2d(&gpu.device, label, [width, height], 1, format, usage)
}

/// A full-screen draw into `target` with only the technique's group 2 bound.
fn fullscreen(encoder: &mut wgpu::CommandEncoder, target: &wgpu::TextureView, pipeline: &wgpu::RenderPipeline, group: &wgpu::BindGroup) {
    penumbra_gpu::draw_fullscreen(encoder, "shadow_volume debug", target, pipeline, &[None, None, Some(group)], None);
}

/// A full-screen pipeline of the resolve module with only group 2 (`layout`).
fn debug_pipeline(gpu: &GpuContext, label: &str, fragment: &str, layout: &wgpu::BindGroupLayout, format: wgpu::TextureFormat) -> wgpu::RenderPipeline {
    let module = penumbra_gpu::shader_module(&gpu.device, label, &super::passes::resolve_source());
    penumbra_gpu::fullscreen_pipeline(
        &gpu.device,
        &penumbra_gpu::Fullscreen { label, module: &module, fragment, groups: &[None, None, Some(layout)], targets: &[Some(format.into())], constants: &[] },
    )
}

pub struct DebugPasses {
    count: wgpu::Texture,
    count_pipeline: wgpu::RenderPipeline,
    wire: wgpu::Texture,
    wire_pipeline: wgpu::RenderPipeline,
    wire_group: wgpu::BindGroup,
    composite: wgpu::Texture,
    composite_pipeline: wgpu::RenderPipeline,
    composite_group: wgpu::BindGroup,
}

impl DebugPasses {
    fn new(sv: &ShadowVolume<'_>, ctx: &FrameContext<'_>) -> Result<DebugPasses, Error> {
        let (gpu, w, h) = (ctx.frame.gpu, ctx.frame.targets.width, ctx.frame.targets.height);
        let device = &gpu.device;
        let count_pipeline = debug_pipeline(gpu, "shadow_volume stencil count", "fs_stencil_count", &sv.passes.resolve_layout, wgpu::TextureFormat::R32Float);
        let d2 = wgpu::TextureViewDimension::D2;
        let fragment = wgpu::ShaderStages::FRAGMENT;
        // Bindings 2 and 3 of resolve.wgsl's group 2 (0 and 1 are the resolve's stencil and
        // volume set).
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow_volume composite"),
            entries: &[layout::float_texture(2, fragment, d2), layout::float_texture(3, fragment, d2)],
        });
        let composite_pipeline = debug_pipeline(gpu, "shadow_volume composite", "fs_composite", &composite_layout, wgpu::TextureFormat::Rgba32Float);
        let wire = texture(gpu, "shadow_volume wireframe", w, h, WIRE_FORMAT);
        let radiance_view = ctx.frame.targets.radiance.create_view(&Default::default());
        let wire_view = wire.create_view(&Default::default());
        let composite_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow_volume composite"),
            layout: &composite_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&radiance_view) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&wire_view) },
            ],
        });
        let wire_layout = layout::bind_group_layout(device, "shadow_volume wireframe", &[layout::storage(0, ALL_STAGES), layout::depth_texture(1, fragment)]);
        let depth = wgpu::BindingResource::TextureView(&ctx.frame.camera_depth_stencil()?.depth_view);
        let wire_group = layout::bind_group(device, "shadow_volume wireframe", &wire_layout, &[sv.stream.as_entire_binding(), depth]);
        let module = penumbra_gpu::shader_module(device, "shadow_volume wireframe", &source());
        let pipeline_layout = layout::pipeline_layout(device, "shadow_volume wireframe", &[Some(&ctx.frame.bindings.frame_layout), None, Some(&wire_layout)]);
        let add = wgpu::BlendComponent { src_factor: wgpu::BlendFactor::One, dst_factor: wgpu::BlendFactor::One, operation: wgpu::BlendOperation::Add };
        let wire_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow_volume wireframe"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState { module: &module, entry_point: Some("vs_wire"), compilation_options: Default::default(), buffers: &[] },
            primitive: wgpu::PrimitiveState { cull_mode: None, unclipped_depth: sv.unclipped_depth(), ..Default::default() },
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_wire"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: WIRE_FORMAT,
                    blend: Some(wgpu::BlendState { color: add, alpha: add }),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Ok(DebugPasses {
            count: texture(gpu, "shadow_volume stencil count", w, h, wgpu::TextureFormat::R32Float),
            count_pipeline,
            wire,
            wire_pipeline,
            wire_group,
            composite: texture(gpu, "shadow_volume composite", w, h, wgpu::TextureFormat::Rgba32Float),
            composite_pipeline,
            composite_group,
        })
    }
}

/// Black, blue, green, yellow, red for 0, 1, 2, 3, ≥ 4; magenta for a negative count.
fn heat(count: f32) -> [f32; 3] {
    const RAMP: [[f32; 3]; 5] = [[0.0, 0.0, 0.0], [0.0, 0.2, 1.0], [0.0, 0.9, 0.2], [1.0, 0.9, 0.0], [1.0, 0.1, 0.0]];
    if count < 0.0 { [1.0, 0.0, 1.0] } else { RAMP[(count as usize).min(4)] }
}

pub fn render(sv: &mut ShadowVolume<'_>, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
    if sv.debug.is_none() {
        sv.debug = Some(DebugPasses::new(sv, ctx)?);
    }
    let gpu = ctx.frame.gpu;
    let lights = sv.lights.len();
    let (want_stencil, want_volumes) = (names.contains(&"stencil"), names.contains(&"volumes"));
    let mut counts = Vec::new();
    for l in 0..lights {
        for set in 0..sv.sets.len() {
            for chunk in 0..sv.chunk_count(set) {
                sv.count_chunk(ctx, l, set, chunk)?;
                if want_volumes {
                    // The stream holds this chunk only: draw it before the next one overwrites it.
                    draw_wire(sv, ctx, l, l == 0 && set == 0 && chunk == 0)?;
                }
            }
            // The count shown is the opaque set's: read it before a translucent set clears it.
            if set == 0 && want_stencil {
                let debug = sv.debug.as_ref().expect("built above");
                let view = debug.count.create_view(&Default::default());
                let group = sv.passes.resolve_group();
                ctx.profiler.gpu_pass(gpu, &format!("shadow_volume/debug_stencil/light{l}"), |encoder, _| {
                    fullscreen(encoder, &view, &debug.count_pipeline, group)
                })?;
                counts.push(read_f32_layer(gpu, &debug.count, 0, 1)?);
            }
        }
    }
    let debug = sv.debug.as_ref().expect("built above");
    let mut images = Vec::new();
    if want_stencil {
        let pixels = (ctx.frame.targets.width * ctx.frame.targets.height) as usize;
        let mut rgb = [vec![0.0; pixels], vec![0.0; pixels], vec![0.0; pixels]];
        for i in 0..pixels {
            let worst = counts.iter().map(|c| c[i]).fold(0.0f32, |w, c| if c < 0.0 || w < 0.0 { w.min(c) } else { w.max(c) });
            for (channel, value) in rgb.iter_mut().zip(heat(worst)) {
                channel[i] = value;
            }
        }
        let mut channels: Vec<(String, Vec<f32>)> = ["R", "G", "B"].into_iter().map(String::from).zip(rgb).collect();
        channels.extend(counts.into_iter().enumerate().map(|(l, c)| (format!("light{l}"), c)));
        images.push(DebugImage { name: "stencil", channels, size: None });
    }
    if want_volumes {
        let view = debug.composite.create_view(&Default::default());
        if lights == 0 {
            ctx.profiler.gpu_pass(gpu, "shadow_volume/debug_clear", |encoder, _| {
                let wire = debug.wire.create_view(&Default::default());
                clear(encoder, &wire)
            })?;
        }
        ctx.profiler.gpu_pass(gpu, "shadow_volume/debug_composite", |encoder, _| {
            fullscreen(encoder, &view, &debug.composite_pipeline, &debug.composite_group)
        })?;
        let texels = read_f32_layer(gpu, &debug.composite, 0, 4)?;
        let channel = |k: usize| texels.iter().skip(k).step_by(4).copied().collect::<Vec<f32>>();
        let fill = channel(3);
        let touched = fill.iter().filter(|f| **f > 0.0).count();
        let fragments: f64 = fill.iter().map(|f| *f as f64).sum();
        log::info!(
            "shadow_volume fill: {touched} of {} pixels touched by volumes ({:.1} %), {fragments:.0} volume fragments ({:.2} per pixel)",
            fill.len(),
            100.0 * touched as f64 / fill.len().max(1) as f64,
            fragments / fill.len().max(1) as f64
        );
        let channels = vec![("R".into(), channel(0)), ("G".into(), channel(1)), ("B".into(), channel(2)), ("A".into(), fill)];
        images.push(DebugImage { name: "volumes", channels, size: None });
    }
    Ok(images)
}

/// The stream's volume triangles (one chunk of one set) added to the wireframe, cleared first
/// when `first`.
fn draw_wire(sv: &ShadowVolume<'_>, ctx: &mut FrameContext<'_>, l: usize, first: bool) -> Result<(), Error> {
    let debug = sv.debug.as_ref().expect("built by render");
    let view = debug.wire.create_view(&Default::default());
    let draws = sv.draws();
    ctx.profiler.gpu_pass(ctx.frame.gpu, &format!("shadow_volume/debug_wire/light{l}"), |encoder, _| {
        let load = if first { wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT) } else { wgpu::LoadOp::Load };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_volume wireframe"),
            color_attachments: &[Some(penumbra_gpu::color_attachment(&view, load))],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &ctx.frame.bindings.frame_group, &[]);
        pass.set_bind_group(2, &debug.wire_group, &[]);
        draws.record(&mut pass, &debug.wire_pipeline, &debug.wire_pipeline);
    })?;
    Ok(())
}

fn clear(encoder: &mut wgpu::CommandEncoder, view: &wgpu::TextureView) {
    penumbra_gpu::color_pass(encoder, "shadow_volume wireframe clear", view, wgpu::Color::TRANSPARENT, None);
}
