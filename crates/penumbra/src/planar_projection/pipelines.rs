//! The render pipelines of `planar_projection`: receiver marking, the stencil reset between
//! batches and the projected occluders, all against the frame's camera depth-stencil.

use crate::frame::VISIBILITY_FORMAT;
use crate::gpu_scene::GpuVertex;
use penumbra_gpu::wgpu;

/// Pushes the projected occluders toward the camera (reversed-Z: larger is nearer), so that
/// they pass the depth test against the receiver they lie on instead of z-fighting with it.
const SHADOW_DEPTH_BIAS: wgpu::DepthBiasState = wgpu::DepthBiasState { constant: 8, slope_scale: 2.0, clamp: 0.0 };

pub struct Pipelines {
    /// Stencil = receiver id where the receiver is the visible surface (equal-depth test):
    /// [back faces culled, both faces] as the G-buffer draws them.
    pub mark: [wgpu::RenderPipeline; 2],
    /// Stencil = 0 everywhere, before the next batch of receiver ids.
    pub stencil_reset: wgpu::RenderPipeline,
    /// Occluders through the shadow matrix: S_l = 0 where the stencil holds the receiver's id,
    /// and the stencil then zeroed so every pixel is written once however many projected
    /// triangles overlap it (the front and back of every closed occluder do).
    pub project: wgpu::RenderPipeline,
}

struct Stencil {
    face: wgpu::StencilFaceState,
    write_mask: u32,
}

fn stencil_op(compare: wgpu::CompareFunction, pass_op: wgpu::StencilOperation) -> Stencil {
    let face =
        wgpu::StencilFaceState { compare, fail_op: wgpu::StencilOperation::Keep, depth_fail_op: wgpu::StencilOperation::Keep, pass_op };
    Stencil { face, write_mask: 0xff }
}

/// The camera depth is read-only here: every state tests it and none writes it.
fn depth_stencil(format: wgpu::TextureFormat, compare: wgpu::CompareFunction, stencil: Stencil, bias: wgpu::DepthBiasState) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format,
        depth_write_enabled: Some(false),
        depth_compare: Some(compare),
        stencil: wgpu::StencilState { front: stencil.face, back: stencil.face, read_mask: 0xff, write_mask: stencil.write_mask },
        bias,
    }
}

struct Stage<'a> {
    vs: &'a str,
    fs: &'a str,
    color_writes: wgpu::ColorWrites,
    cull_mode: Option<wgpu::Face>,
    depth_stencil: wgpu::DepthStencilState,
}

impl Pipelines {
    /// `layout`: groups 0 (frame), 1 (light) and 2 (the projections); `depth_format` the
    /// camera depth-stencil's.
    pub fn new(device: &wgpu::Device, source: &str, layout: &wgpu::PipelineLayout, depth_format: wgpu::TextureFormat) -> Pipelines {
        let module = penumbra_gpu::shader_module(device, "planar_projection", source);
        let no_bias = wgpu::DepthBiasState::default();
        use wgpu::{ColorWrites as W, CompareFunction as C, StencilOperation as S};
        let build = |label: &str, vs, fs, color_writes, cull_mode, depth_stencil| pipeline(device, &module, layout, label, Stage { vs, fs, color_writes, cull_mode, depth_stencil });
        let culled = Some(wgpu::Face::Back);
        let mark_state = || depth_stencil(depth_format, C::Equal, stencil_op(C::Always, S::Replace), no_bias);
        // The marking and the stencil reset share the S_l pass but write no colour.
        let quiet = "fs_stencil_only";
        Pipelines {
            mark: [
                build("planar_projection mark", "vs_camera", quiet, W::empty(), culled, mark_state()),
                build("planar_projection mark", "vs_camera", quiet, W::empty(), None, mark_state()),
            ],
            stencil_reset: build(
                "planar_projection stencil reset",
                "vs_fullscreen",
                quiet,
                W::empty(),
                None,
                depth_stencil(depth_format, C::Always, stencil_op(C::Always, S::Zero), no_bias),
            ),
            project: build(
                "planar_projection project",
                "vs_project",
                "fs_project",
                W::ALL,
                None,
                depth_stencil(depth_format, C::GreaterEqual, stencil_op(C::Equal, S::Zero), SHADOW_DEPTH_BIAS),
            ),
        }
    }
}

fn pipeline(device: &wgpu::Device, module: &wgpu::ShaderModule, layout: &wgpu::PipelineLayout, label: &str, stage: Stage) -> wgpu::RenderPipeline {
    // Positions only (location 0 of GpuVertex); the full-screen passes take no vertex buffer.
    let attributes = wgpu::vertex_attr_array![0 => Float32x3];
    let vertex_buffer = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<GpuVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &attributes,
    };
    let buffers = if stage.vs == "vs_fullscreen" { vec![] } else { vec![Some(vertex_buffer)] };
    let targets = [Some(wgpu::ColorTargetState { format: VISIBILITY_FORMAT, blend: None, write_mask: stage.color_writes })];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState { module, entry_point: Some(stage.vs), compilation_options: Default::default(), buffers: &buffers },
        primitive: wgpu::PrimitiveState { front_face: wgpu::FrontFace::Ccw, cull_mode: stage.cull_mode, ..Default::default() },
        depth_stencil: Some(stage.depth_stencil),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module, entry_point: Some(stage.fs), compilation_options: Default::default(), targets: &targets }),
        multiview_mask: None,
        cache: None,
    })
}
