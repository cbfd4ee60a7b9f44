//! Translucent surfaces seen by the camera, drawn over the shaded frame.
//!
//! The G-buffer holds the first opaque surface (the comparison's points); translucent
//! surfaces are depth-peeled (Everitt 2001) into at most [`MAX_LAYERS`] layers, nearest first,
//! each exactly sorted per pixel rather than per object. A layer is put into the frame's own
//! G-buffer and camera depth-stencil, after the opaque frame's are copied aside, so the
//! technique shadows it as it shadows any frame (its own passes, light sets over the
//! G-buffer, the reference's tracer on the read-back points all see the layer as the frame),
//! and the frame's shade pass lights it. Each layer is accumulated front to back under what
//! is in front of it (C += T · α · L, T ·= 1 − α), and the opaque radiance shows through
//! what is left: L = C + T · L_opaque. Then the opaque G-buffer, depth-stencil and S_l are
//! copied back, so every output but the radiance stays the first opaque surface's.
//!
//! Cost, only in frames that see translucent surfaces: the copies (five screen-sized
//! textures and the S_l array, there and back), per layer a peel pass over the translucent
//! meshes, the technique's passes, a shade pass and a composite pass; an occlusion query after
//! each peel stops at the first empty layer.

use super::gbuffer::{GbufferPass, PipelineKey, SurfaceDraws, SurfacePipelineSpec};
use super::{FrameBindings, FrameTargets, GBUFFER_FORMAT, RADIANCE_FORMAT, Terminator};
use crate::gpu_scene::{GpuScene, MeshDraw};
use penumbra_gpu::layout;
use penumbra_gpu::wgpu;
use penumbra_gpu::{GpuContext, GpuError, PassTimestamps};
use penumbra_scene::Coverage;

/// The most translucent layers a pixel shows; what lies behind them is hidden, as if the last
/// layer were opaque to the camera (its shadows are unaffected).
pub const MAX_LAYERS: u32 = 4;

pub fn source() -> String {
    crate::shaders::screen_space_source(include_str!("translucent.wgsl"))
}

/// A copy of a texture: same size, format and layers, copyable both ways and sampled.
fn copy_of(gpu: &GpuContext, label: &str, texture: &wgpu::Texture) -> wgpu::Texture {
    let usage = wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING;
    let size = [texture.width(), texture.height()];
    penumbra_gpu::texture_2d(&gpu.device, label, size, texture.depth_or_array_layers(), texture.format(), usage)
}

fn copy(encoder: &mut wgpu::CommandEncoder, from: &wgpu::Texture, to: &wgpu::Texture) {
    encoder.copy_texture_to_texture(from.as_image_copy(), to.as_image_copy(), from.size());
}

fn depth_aspect(texture: &wgpu::Texture) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor { aspect: wgpu::TextureAspect::DepthOnly, ..Default::default() })
}

pub struct TranslucentPass {
    peel: SurfaceDraws,
    /// Group 1 of the peel: the opaque depth, the previous layer's, and whether it is the first.
    peel_groups: [wgpu::BindGroup; 2],
    saved: SavedFrame,
    previous_depth: wgpu::Texture,
    accumulation: Accumulation,
    radiance_view: wgpu::TextureView,
    samples: SampleCount,
}

/// The opaque frame's G-buffer, depth-stencil, S_l and radiance, kept while the layers use the
/// frame's own.
struct SavedFrame {
    gbuffer: [wgpu::Texture; 4],
    depth: wgpu::Texture,
    visibility: wgpu::Texture,
    ambient_occlusion: wgpu::Texture,
    radiance: wgpu::Texture,
}

/// The (C, T) ping-pong targets and the passes that write them: layer k's composite reads
/// `targets[k % 2]` and writes the other; the finish reads the last one written under the saved
/// opaque radiance.
struct Accumulation {
    targets: [wgpu::TextureView; 2],
    composite: wgpu::RenderPipeline,
    composite_groups: [wgpu::BindGroup; 2],
    finish: wgpu::RenderPipeline,
    finish_groups: [wgpu::BindGroup; 2],
}

/// An occlusion query of how many samples the last peel drew, and where it is read back.
struct SampleCount {
    query: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    staging: wgpu::Buffer,
}

impl TranslucentPass {
    /// None when no mesh of the scene is translucent.
    pub fn new(gpu: &GpuContext, scene: &GpuScene, gbuffer: &GbufferPass, targets: &FrameTargets, bindings: &FrameBindings) -> Option<TranslucentPass> {
        let meshes: Vec<&MeshDraw> = {
            let mut m: Vec<&MeshDraw> = scene.mesh_indices.iter().filter(|d| d.coverage == Coverage::Translucent && !d.indices.is_empty()).collect();
            m.sort_by_key(|d| d.indices.start);
            m
        };
        if meshes.is_empty() {
            return None;
        }
        let device = &gpu.device;
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let peel_layout = layout::bind_group_layout(device, "translucent peel", &[layout::depth_texture(0, fragment), layout::depth_texture(1, fragment), layout::uniform(2, fragment)]);
        let module = penumbra_gpu::shader_module(device, "translucent peel", &super::gbuffer::source(Terminator::Raw));
        let pipeline_layout = layout::pipeline_layout(device, "translucent peel", &[Some(&gbuffer.group_layout), Some(&peel_layout), None, Some(&scene.textures.layout)]);
        let targets_4 = [Some(GBUFFER_FORMAT.into()), Some(GBUFFER_FORMAT.into()), Some(GBUFFER_FORMAT.into()), Some(GBUFFER_FORMAT.into())];
        let spec = SurfacePipelineSpec {
            label: "translucent/peel",
            module: &module,
            layout: &pipeline_layout,
            depth_format: targets.depth_stencil.format,
            targets: &targets_4,
            fragment: |_| "fs_peel",
            constants: &[("PEEL", 1.0)],
        };
        // Shadows on translucent layers are decided at their triangles (no terminator offset).
        let key = |mesh: &MeshDraw| PipelineKey { double_sided: mesh.double_sided, offset: false, textured: mesh.textured, cutout: false };
        let peel = SurfaceDraws::new(device, &meshes, key, &spec);

        let saved = SavedFrame {
            gbuffer: [0, 1, 2, 3].map(|i| copy_of(gpu, "saved gbuffer", &targets.gbuffer[i])),
            depth: copy_of(gpu, "saved camera depth", &targets.depth_stencil.texture),
            visibility: copy_of(gpu, "saved S_l", &targets.visibility),
            ambient_occlusion: copy_of(gpu, "saved AO", &targets.ambient_occlusion),
            radiance: copy_of(gpu, "saved radiance", &targets.radiance),
        };
        let previous_depth = copy_of(gpu, "previous layer depth", &targets.depth_stencil.texture);
        let (opaque_view, previous_view) = (depth_aspect(&saved.depth), depth_aspect(&previous_depth));
        let peel_groups = [1u32, 0].map(|first| {
            let uniform = penumbra_gpu::uniform_buffer(device, "translucent peel", &[first, 0, 0, 0]);
            let resources = [wgpu::BindingResource::TextureView(&opaque_view), wgpu::BindingResource::TextureView(&previous_view), uniform.as_entire_binding()];
            layout::bind_group(device, "translucent peel", &peel_layout, &resources)
        });

        let size = [targets.width, targets.height];
        // Read back for a technique that computes its radiance on the CPU.
        let usage = penumbra_gpu::TARGET_USAGE | wgpu::TextureUsages::COPY_SRC;
        let accumulated = [0, 1].map(|_| penumbra_gpu::texture_2d(device, "translucent (C, T)", size, 1, RADIANCE_FORMAT, usage).create_view(&Default::default()));
        let d2 = wgpu::TextureViewDimension::D2;
        let screen = layout::SCREEN;
        let pair_layout = layout::bind_group_layout(device, "translucent group 1", &[layout::float_texture(0, screen, d2), layout::float_texture(1, screen, d2)]);
        let radiance_view = targets.radiance.create_view(&Default::default());
        let saved_radiance_view = saved.radiance.create_view(&Default::default());
        let pair = |radiance: &wgpu::TextureView, accumulated: &wgpu::TextureView| {
            let resources = [wgpu::BindingResource::TextureView(radiance), wgpu::BindingResource::TextureView(accumulated)];
            layout::bind_group(device, "translucent group 1", &pair_layout, &resources)
        };
        // Layer k reads accumulated[k % 2] and writes the other.
        let composite_groups = [pair(&radiance_view, &accumulated[0]), pair(&radiance_view, &accumulated[1])];
        let finish_groups = [pair(&saved_radiance_view, &accumulated[0]), pair(&saved_radiance_view, &accumulated[1])];
        let module = penumbra_gpu::shader_module(device, "translucent", &source());
        let pipeline = |label, fragment| {
            let fullscreen = penumbra_gpu::Fullscreen {
                label,
                module: &module,
                fragment,
                groups: &[Some(&bindings.frame_layout), Some(&pair_layout)],
                targets: &[Some(RADIANCE_FORMAT.into())],
                constants: &[],
            };
            penumbra_gpu::fullscreen_pipeline(device, &fullscreen)
        };
        let accumulation = Accumulation {
            targets: accumulated,
            composite: pipeline("translucent/composite", "fs_composite"),
            composite_groups,
            finish: pipeline("translucent/finish", "fs_finish"),
            finish_groups,
        };
        let buffer = |label, usage| device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: 8, usage, mapped_at_creation: false });
        let samples = SampleCount {
            query: device.create_query_set(&wgpu::QuerySetDescriptor { label: Some("translucent samples"), ty: wgpu::QueryType::Occlusion, count: 1 }),
            resolve: buffer("translucent samples", wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
            staging: buffer("translucent samples staging", wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ),
        };
        Some(TranslucentPass { peel, peel_groups, saved, previous_depth, accumulation, radiance_view, samples })
    }

    /// Copies the opaque frame aside and clears the accumulation: before the first peel.
    pub fn save(&self, encoder: &mut wgpu::CommandEncoder, targets: &FrameTargets) {
        for (from, to) in targets.gbuffer.iter().zip(&self.saved.gbuffer) {
            copy(encoder, from, to);
        }
        copy(encoder, &targets.depth_stencil.texture, &self.saved.depth);
        copy(encoder, &targets.visibility, &self.saved.visibility);
        copy(encoder, &targets.ambient_occlusion, &self.saved.ambient_occlusion);
        copy(encoder, &targets.radiance, &self.saved.radiance);
        // (C, T) = (0, 1): nothing in front yet.
        let clear = wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: 1.0 };
        penumbra_gpu::color_pass(encoder, "translucent (C, T) clear", &self.accumulation.targets[0], clear, None);
    }

    /// Peels layer `layer` into the frame's G-buffer and depth-stencil, counting its samples.
    pub fn record_peel(&self, encoder: &mut wgpu::CommandEncoder, scene: &GpuScene, gbuffer: &GbufferPass, targets: &FrameTargets, layer: u32, stamps: Option<PassTimestamps<'_>>) {
        let clear = |view| Some(penumbra_gpu::color_attachment(view, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT)));
        let v = &targets.gbuffer_views;
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("translucent/peel"),
                color_attachments: &[clear(&v[0]), clear(&v[1]), clear(&v[2]), clear(&v[3])],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth_stencil.view,
                    // reversed-Z: clear to the far plane
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Store }),
                }),
                timestamp_writes: stamps.as_ref().map(|t| t.render()),
                occlusion_query_set: Some(&self.samples.query),
                multiview_mask: None,
            });
            pass.set_bind_group(0, &gbuffer.group, &[]);
            pass.set_bind_group(1, &self.peel_groups[(layer > 0) as usize], &[]);
            pass.begin_occlusion_query(0);
            self.peel.record(&mut pass, scene);
            pass.end_occlusion_query();
        }
        encoder.resolve_query_set(&self.samples.query, 0..1, &self.samples.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.samples.resolve, 0, &self.samples.staging, 0, 8);
    }

    /// The samples the last peel drew (0: the layer is empty and the layers are done).
    pub fn peeled_samples(&self, gpu: &GpuContext) -> Result<u64, GpuError> {
        let bytes = penumbra_gpu::map_read(gpu, &self.samples.staging)?;
        Ok(u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")))
    }

    /// Adds layer `layer` (shaded into the radiance target) under the layers in front of it,
    /// and keeps its depth for the next peel.
    pub fn record_composite(&self, encoder: &mut wgpu::CommandEncoder, bindings: &FrameBindings, targets: &FrameTargets, layer: u32, stamps: Option<PassTimestamps<'_>>) {
        let k = (layer % 2) as usize;
        let a = &self.accumulation;
        let groups = [Some(&bindings.frame_group), Some(&a.composite_groups[k])];
        penumbra_gpu::draw_fullscreen(encoder, "translucent/composite", &a.targets[1 - k], &a.composite, &groups, stamps);
        copy(encoder, &targets.depth_stencil.texture, &self.previous_depth);
    }

    /// The radiance target = C + T · the opaque radiance, after `layers` layers; then the
    /// opaque frame's G-buffer, depth-stencil, S_l and AO are put back.
    pub fn record_finish(&self, encoder: &mut wgpu::CommandEncoder, bindings: &FrameBindings, targets: &FrameTargets, layers: u32, stamps: Option<PassTimestamps<'_>>) {
        let a = &self.accumulation;
        let groups = [Some(&bindings.frame_group), Some(&a.finish_groups[(layers % 2) as usize])];
        penumbra_gpu::draw_fullscreen(encoder, "translucent/finish", &self.radiance_view, &a.finish, &groups, stamps);
        for (from, to) in self.saved.gbuffer.iter().zip(&targets.gbuffer) {
            copy(encoder, from, to);
        }
        copy(encoder, &self.saved.depth, &targets.depth_stencil.texture);
        copy(encoder, &self.saved.visibility, &targets.visibility);
        copy(encoder, &self.saved.ambient_occlusion, &targets.ambient_occlusion);
    }

    /// The accumulated (C, T) after `layers` layers, read back: for a technique whose radiance
    /// is its own (computed on the CPU), which the frame composes with it there.
    pub fn read_accumulated(&self, gpu: &GpuContext, layers: u32) -> Result<Vec<[f32; 4]>, GpuError> {
        let texture = self.accumulation.targets[(layers % 2) as usize].texture();
        let values = penumbra_gpu::read_texture_layer(gpu, texture, 0, 16)?;
        Ok(bytemuck::cast_slice::<u8, [f32; 4]>(&values).to_vec())
    }
}
