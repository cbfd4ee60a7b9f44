//! The render pipelines of `projective_texture`: the light's id pass and the projection of
//! its id texture onto the receivers.

use crate::frame::visibility_pipeline;
use crate::gpu_scene::GpuVertex;
use crate::technique::FrameResources;
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;

/// Per texel the id (mesh index + 1) of the mesh nearest the light and its depth, bitcast.
pub const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
pub const ID_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The technique's two group-2 layouts.
pub struct Layouts {
    /// The id pass: the light's clip_from_world (vertex stage).
    pub ids: wgpu::BindGroupLayout,
    /// The projection pass: the light's projection and its id texture.
    pub lookup: wgpu::BindGroupLayout,
}

impl Layouts {
    pub fn new(device: &wgpu::Device) -> Layouts {
        Layouts {
            ids: layout::bind_group_layout(device, "projective_texture id view", &[layout::uniform(0, wgpu::ShaderStages::VERTEX)]),
            lookup: layout::bind_group_layout(device, "projective_texture lookup", &[layout::uniform(0, SCREEN), layout::uint_texture(1, SCREEN)]),
        }
    }
}

pub struct Pipelines {
    /// The light's id pass: both faces drawn (a single-sided quad casts whichever side faces
    /// the light), nearest the light wins.
    pub ids: wgpu::RenderPipeline,
    pub lookup: wgpu::RenderPipeline,
}

impl Pipelines {
    /// `constants`: the lookup's WGSL overrides FILTER and BLUR.
    pub fn new(setup: &FrameResources<'_>, lookup_source: &str, ids_source: &str, layouts: &Layouts, constants: &[(&str, f64)]) -> Pipelines {
        let device = &setup.gpu.device;
        Pipelines {
            ids: id_pipeline(device, &penumbra_gpu::shader_module(device, "projective_texture ids", ids_source), &layouts.ids),
            lookup: visibility_pipeline(setup, "projective_texture lookup", lookup_source, "fs_project", Some(&layouts.lookup), constants),
        }
    }
}

fn id_pipeline(device: &wgpu::Device, module: &wgpu::ShaderModule, layout: &wgpu::BindGroupLayout) -> wgpu::RenderPipeline {
    let pipeline_layout = layout::pipeline_layout(device, "projective_texture ids", &[None, None, Some(layout)]);
    let attributes = wgpu::vertex_attr_array![0 => Float32x3];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("projective_texture ids"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_ids"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<GpuVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attributes,
            })],
        },
        primitive: wgpu::PrimitiveState { front_face: wgpu::FrontFace::Ccw, cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: ID_DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            // reversed-Z: nearer is larger
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module, entry_point: Some("fs_ids"), compilation_options: Default::default(), targets: &[Some(ID_FORMAT.into())] }),
        multiview_mask: None,
        cache: None,
    })
}
