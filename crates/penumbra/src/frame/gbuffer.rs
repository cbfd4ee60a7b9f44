//! The G-buffer pass: every mesh drawn once from the camera into the G-buffer and the frame's
//! camera depth-stencil, the one camera depth pass of the frame (techniques that test against
//! camera depth load it, [`crate::technique::FrameInput::CameraDepthStencil`]).

use super::{FrameTargets, GBUFFER_FORMAT, Terminator};
use crate::gpu_scene::{GpuScene, GpuVertex};
use penumbra_gpu::layout::{self, ALL_STAGES};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::{Value, constants};
use penumbra_gpu::{GpuContext, PassTimestamps};

/// The G-buffer module: with `Terminator::Offset`, `fs_gbuffer_offset` writes each fragment's
/// shadow offset from its triangle (`@builtin(primitive_index)`), otherwise `fs_gbuffer`
/// writes 0.
pub fn source(terminator: Terminator) -> String {
    let base = [crate::shaders::FRAME_UNIFORM, include_str!("gbuffer.wgsl")].join("\n");
    match terminator {
        Terminator::Raw => base,
        Terminator::Offset => {
            let words = constants(&[("VERTEX_WORDS", Value::U32((std::mem::size_of::<GpuVertex>() / 4) as u32))]);
            ["enable primitive_index;", &words, &base, include_str!("gbuffer_terminator.wgsl")].join("\n")
        }
    }
}

/// The terminator the G-buffer pass can honour: `Offset` needs primitive indices in fragment
/// shaders (wgpu's PRIMITIVE_INDEX: Vulkan's geometryShader); without them it says so once and
/// decides shadows at the triangles themselves.
fn supported(gpu: &GpuContext, terminator: Terminator) -> Terminator {
    if terminator == Terminator::Offset && !gpu.device.features().contains(wgpu::Features::PRIMITIVE_INDEX) {
        static SAID: std::sync::Once = std::sync::Once::new();
        SAID.call_once(|| log::warn!("this GPU has no primitive indices in fragment shaders: --terminator offset falls back to raw"));
        return Terminator::Raw;
    }
    terminator
}

pub struct GbufferPass {
    /// Back faces culled: single-sided materials (glTF's default).
    culled: wgpu::RenderPipeline,
    /// Both faces drawn: double-sided materials.
    unculled: wgpu::RenderPipeline,
    /// With the terminator offset, the same without it (`fs_gbuffer`) for flat meshes, whose
    /// offset is 0: culled, unculled. Its storage reads cost llvmpipe more than the rest of
    /// the pass (sphere-box-100k at 1080p: gbuffer 150 ms raw, 390 ms offset on every mesh).
    flat: Option<[wgpu::RenderPipeline; 2]>,
    /// The draws with `flat` (`GpuScene::terminator_draws`), made once.
    terminator_draws: Vec<crate::gpu_scene::MeshDraw>,
    /// The frame uniform, the materials, and the vertex and index buffers as words.
    group: wgpu::BindGroup,
    /// The terminator the pass honours (see `supported`), which the renderer's settings carry.
    pub terminator: Terminator,
    /// Whether any material emits. Without, the emission target is not attached: it keeps
    /// the zeros it was created with, and the pass writes 48 bytes a pixel instead of 64.
    writes_emission: bool,
}

impl GbufferPass {
    /// `frame_uniform`: the frame's uniform buffer (group 0, binding 0 of every pass).
    pub fn new(gpu: &GpuContext, scene: &GpuScene, frame_uniform: &wgpu::Buffer, depth_format: wgpu::TextureFormat, terminator: Terminator) -> GbufferPass {
        let device = &gpu.device;
        let terminator = supported(gpu, terminator);
        let module = penumbra_gpu::shader_module(device, "gbuffer", &source(terminator));
        let fragment_entry = match terminator {
            Terminator::Offset => "fs_gbuffer_offset",
            Terminator::Raw => "fs_gbuffer",
        };
        // Not the frame's group 0: that one samples the G-buffer this pass writes.
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let mut entries = vec![layout::uniform(0, ALL_STAGES), layout::storage(1, fragment)];
        let mut resources = vec![frame_uniform.as_entire_binding(), scene.materials.as_entire_binding()];
        if terminator == Terminator::Offset {
            entries.extend([layout::storage(2, fragment), layout::storage(3, fragment)]);
            resources.extend([scene.vertices.as_entire_binding(), scene.indices.as_entire_binding()]);
        }
        let group_layout = layout::bind_group_layout(device, "gbuffer group 0", &entries);
        let group = layout::bind_group(device, "gbuffer group 0", &group_layout, &resources);
        let pipeline_layout = layout::pipeline_layout(device, "gbuffer", &[Some(&group_layout)]);
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32, 3 => Uint32];
        let writes_emission = scene.has_emission;
        let targets = [Some(GBUFFER_FORMAT.into()), Some(GBUFFER_FORMAT.into()), Some(GBUFFER_FORMAT.into()), writes_emission.then(|| GBUFFER_FORMAT.into())];
        let pipeline = |cull_mode, fragment_entry| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("gbuffer"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_gbuffer"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<GpuVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState { front_face: wgpu::FrontFace::Ccw, cull_mode, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: depth_format,
                    depth_write_enabled: Some(true),
                    // reversed-Z: nearer is larger
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState { module: &module, entry_point: Some(fragment_entry), compilation_options: Default::default(), targets: &targets }),
                multiview_mask: None,
                cache: None,
            })
        };
        let back = Some(wgpu::Face::Back);
        let flat = (terminator == Terminator::Offset).then(|| [pipeline(back, "fs_gbuffer"), pipeline(None, "fs_gbuffer")]);
        let terminator_draws = if flat.is_some() { scene.terminator_draws() } else { Vec::new() };
        GbufferPass { culled: pipeline(back, fragment_entry), unculled: pipeline(None, fragment_entry), flat, terminator_draws, group, terminator, writes_emission }
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, scene: &GpuScene, targets: &FrameTargets, stamps: Option<PassTimestamps<'_>>) {
        let clear = |view| Some(penumbra_gpu::color_attachment(view, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT)));
        let v = &targets.gbuffer_views;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("gbuffer"),
            color_attachments: &[clear(&v[0]), clear(&v[1]), clear(&v[2]), if self.writes_emission { clear(&v[3]) } else { None }],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth_stencil.view,
                // reversed-Z: clear to the far plane
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                // Scratch for the techniques, which clear it in their own passes.
                stencil_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Discard }),
            }),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.group, &[]);
        pass.set_vertex_buffer(0, scene.vertices.slice(..));
        pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        match &self.flat {
            None => scene.draw_culled_and_unculled(&mut pass, &self.culled, &self.unculled),
            Some([flat_culled, flat_unculled]) => {
                for draw in &self.terminator_draws {
                    let pipeline = match (draw.flat, draw.double_sided) {
                        (false, false) => &self.culled,
                        (false, true) => &self.unculled,
                        (true, false) => flat_culled,
                        (true, true) => flat_unculled,
                    };
                    let first_triangle = draw.indices.start / 3;
                    pass.set_pipeline(pipeline);
                    pass.draw_indexed(draw.indices.clone(), 0, first_triangle..first_triangle + 1);
                }
            }
        }
    }
}
