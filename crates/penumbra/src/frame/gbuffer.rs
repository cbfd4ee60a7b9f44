//! The G-buffer pass: every mesh drawn once from the camera into the G-buffer and the frame's
//! camera depth-stencil, the one camera depth pass of the frame (techniques that test against
//! camera depth load it, [`crate::technique::FrameInput::CameraDepthStencil`]).

use super::{FrameTargets, GBUFFER_FORMAT, Terminator};
use crate::gpu_scene::{GpuScene, GpuVertex, MeshDraw};
use penumbra_gpu::layout::{self, ALL_STAGES};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::{Value, constants};
use penumbra_gpu::{GpuContext, PassTimestamps};

/// The G-buffer module: with `Terminator::Offset`, `fs_gbuffer_offset` writes each fragment's
/// shadow offset from its triangle (`@builtin(primitive_index)`), otherwise `fs_gbuffer`
/// writes 0.
pub fn source(terminator: Terminator) -> String {
    let base = [crate::shaders::FRAME_UNIFORM, crate::shaders::MATERIAL, include_str!("gbuffer.wgsl")].join("\n");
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
    draws: SurfaceDraws,
    /// The frame uniform, the materials, and (with the offset) the vertex and index buffers as
    /// words.
    pub(super) group: wgpu::BindGroup,
    pub(super) group_layout: wgpu::BindGroupLayout,
    /// The terminator the pass honours (see `supported`), which the renderer's settings carry.
    pub terminator: Terminator,
    /// Whether any material emits. Without, the emission target is not attached: it keeps
    /// the zeros it was created with, and the pass writes 48 bytes a pixel instead of 64.
    writes_emission: bool,
}

/// What tells one pipeline drawing the scene's surfaces from the camera from another.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) struct PipelineKey {
    pub double_sided: bool,
    /// Writes the terminator offset (`fs_gbuffer_offset`): a smooth mesh under `Offset`. Flat
    /// meshes' offset is 0, and its storage reads cost llvmpipe more than the rest of the pass
    /// (sphere-box-100k at 1080p: gbuffer 150 ms raw, 390 ms offset on every mesh).
    pub offset: bool,
    pub textured: bool,
    pub cutout: bool,
}

/// How a pass that draws the scene's surfaces with the G-buffer's vertex shader builds its
/// pipelines (the G-buffer, translucent.rs's peeling).
pub(super) struct SurfacePipelineSpec<'a> {
    pub label: &'a str,
    pub module: &'a wgpu::ShaderModule,
    pub layout: &'a wgpu::PipelineLayout,
    pub depth_format: wgpu::TextureFormat,
    pub targets: &'a [Option<wgpu::ColorTargetState>],
    /// The fragment entry point for a key.
    pub fragment: fn(PipelineKey) -> &'static str,
    /// Override constants beside `TEXTURED` and `CUTOUT`.
    pub constants: &'a [(&'a str, f64)],
}

impl SurfacePipelineSpec<'_> {
    pub fn pipeline(&self, device: &wgpu::Device, key: PipelineKey) -> wgpu::RenderPipeline {
        let constants: Vec<(&str, f64)> =
            [("TEXTURED", key.textured as u32 as f64), ("CUTOUT", key.cutout as u32 as f64)].into_iter().chain(self.constants.iter().copied()).collect();
        let options = || wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(self.label),
            layout: Some(self.layout),
            vertex: wgpu::VertexState {
                module: self.module,
                entry_point: Some("vs_gbuffer"),
                compilation_options: options(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<GpuVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &VERTEX_ATTRIBUTES,
                })],
            },
            primitive: wgpu::PrimitiveState {
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: if key.double_sided { None } else { Some(wgpu::Face::Back) },
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: self.depth_format,
                depth_write_enabled: Some(true),
                // reversed-Z: nearer is larger
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState { module: self.module, entry_point: Some((self.fragment)(key)), compilation_options: options(), targets: self.targets }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// One draw call over the scene's index buffer.
struct SurfaceDraw {
    indices: std::ops::Range<u32>,
    pipeline: usize,
    /// The material whose texture it binds (any of its materials when it samples none).
    material: u32,
}

/// The draw calls of a pass over some of the scene's meshes: adjacent meshes with the same
/// pipeline merged into one draw (unless they bind different textures), made once.
pub(super) struct SurfaceDraws {
    pipelines: Vec<wgpu::RenderPipeline>,
    draws: Vec<SurfaceDraw>,
}

impl SurfaceDraws {
    /// `meshes` in index-buffer order, each drawn with the pipeline of `key(mesh)`.
    pub fn new(device: &wgpu::Device, meshes: &[&MeshDraw], key: impl Fn(&MeshDraw) -> PipelineKey, spec: &SurfacePipelineSpec<'_>) -> SurfaceDraws {
        let mut keys: Vec<PipelineKey> = Vec::new();
        let mut draws: Vec<SurfaceDraw> = Vec::new();
        for mesh in meshes {
            let key = key(mesh);
            let index = keys.iter().position(|k| *k == key).unwrap_or_else(|| {
                keys.push(key);
                keys.len() - 1
            });
            match draws.last_mut() {
                Some(last) if last.pipeline == index && last.indices.end == mesh.indices.start && (!key.textured || last.material == mesh.material) => {
                    last.indices.end = mesh.indices.end;
                }
                _ => draws.push(SurfaceDraw { indices: mesh.indices.clone(), pipeline: index, material: mesh.material }),
            }
        }
        SurfaceDraws { pipelines: keys.into_iter().map(|key| spec.pipeline(device, key)).collect(), draws }
    }

    /// Draws them; the pass has its other groups bound.
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>, scene: &GpuScene) {
        pass.set_vertex_buffer(0, scene.vertices.slice(..));
        pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        for draw in &self.draws {
            // Each draw's one instance is its first triangle's index, so that the offset's
            // `@builtin(primitive_index)` + `@builtin(instance_index)` names the triangle.
            let first_triangle = draw.indices.start / 3;
            pass.set_pipeline(&self.pipelines[draw.pipeline]);
            pass.set_bind_group(3, &scene.textures.groups[draw.material as usize], &[]);
            pass.draw_indexed(draw.indices.clone(), 0, first_triangle..first_triangle + 1);
        }
    }
}

impl GbufferPass {
    /// `frame_uniform`: the frame's uniform buffer (group 0, binding 0 of every pass).
    pub fn new(gpu: &GpuContext, scene: &GpuScene, frame_uniform: &wgpu::Buffer, depth_format: wgpu::TextureFormat, terminator: Terminator) -> GbufferPass {
        let device = &gpu.device;
        let terminator = supported(gpu, terminator);
        let module = penumbra_gpu::shader_module(device, "gbuffer", &source(terminator));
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
        // Group 3 is the draw's material texture (common/material.wgsl).
        let pipeline_layout = layout::pipeline_layout(device, "gbuffer", &[Some(&group_layout), None, None, Some(&scene.textures.layout)]);
        let writes_emission = scene.has_emission;
        let targets = [Some(GBUFFER_FORMAT.into()), Some(GBUFFER_FORMAT.into()), Some(GBUFFER_FORMAT.into()), writes_emission.then(|| GBUFFER_FORMAT.into())];
        let spec = SurfacePipelineSpec {
            label: "gbuffer",
            module: &module,
            layout: &pipeline_layout,
            depth_format,
            targets: &targets,
            fragment: |key| if key.offset { "fs_gbuffer_offset" } else { "fs_gbuffer" },
            constants: &[],
        };
        let key = |mesh: &MeshDraw| PipelineKey {
            double_sided: mesh.double_sided,
            offset: terminator == Terminator::Offset && !mesh.flat,
            textured: mesh.textured,
            cutout: mesh.coverage == penumbra_scene::Coverage::Cutout,
        };
        let draws = SurfaceDraws::new(device, &scene.surface_meshes(), key, &spec);
        GbufferPass { draws, group, group_layout, terminator, writes_emission }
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
        self.draws.record(&mut pass, scene);
    }
}

/// The attributes of [`GpuVertex`], at locations 0 to 4.
pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32, 3 => Uint32, 4 => Float32x2];
