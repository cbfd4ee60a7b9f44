//! The render pipelines of `shadow_map`: the caster pass (depth only, from the light) and the
//! screen-space lookup.

use crate::gpu_scene::GpuVertex;
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;

/// Reversed-Z float depth: precision relative to the depth itself (see light_space.rs).
pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct Layouts {
    /// Caster pass group 2: the face's clip_from_world (and, for moments, the light).
    pub caster: wgpu::BindGroupLayout,
    /// Lookup group 2: `ShadowLight`, the depth atlas, the comparison sampler, the moments and
    /// the gather sampler.
    pub lookup: wgpu::BindGroupLayout,
}

impl Layouts {
    pub fn new(device: &wgpu::Device) -> Layouts {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        Layouts {
            caster: layout::bind_group_layout(device, "shadow_map caster", &[layout::uniform(0, wgpu::ShaderStages::VERTEX | fragment)]),
            lookup: layout::bind_group_layout(
                device,
                "shadow_map lookup",
                &[
                    layout::uniform(0, SCREEN),
                    layout::depth_texture(1, fragment),
                    layout::comparison_sampler(2, fragment),
                    layout::float_texture(3, SCREEN, wgpu::TextureViewDimension::D2),
                    layout::non_filtering_sampler(4, fragment),
                ],
            ),
        }
    }
}

/// A caster pipeline's colour output (the moments of VSM and ESM): fragment entry point,
/// its override constants, the target format.
pub struct CasterFragment<'a> {
    pub entry: &'a str,
    pub constants: &'a [(&'a str, f64)],
    pub format: wgpu::TextureFormat,
}

/// The caster pipelines of one instance: through each face's matrix (spot, cube,
/// directional), and onto paraboloids (`omni=paraboloid`) when a light has paraboloid faces.
pub struct Casters {
    matrix: wgpu::RenderPipeline,
    paraboloid: Option<wgpu::RenderPipeline>,
    /// Through each face's matrix, only the triangles facing the light (closed meshes,
    /// `casters::light_facing_meshes`), whose framebuffer winding is counter-clockwise (0) or
    /// clockwise (1).
    light_facing: [wgpu::RenderPipeline; 2],
}

impl Casters {
    /// Both faces drawn (a closed room's walls and single-sided quads cast whichever side faces
    /// the light), and for closed meshes only the side facing the light; depth clamped instead of clipped when `unclipped_depth`, except on
    /// paraboloids, whose vertex shader culls what lies behind the face by depth clipping.
    /// The paraboloid pipeline reads tessellated position-only vertices (tessellate.rs).
    /// With a `fragment` (moments.wgsl) the vertex entry point is `vs_moments`, else the
    /// depth-only `vs_caster` (caster.wgsl).
    pub fn new(
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        caster_layout: &wgpu::BindGroupLayout,
        bias: wgpu::DepthBiasState,
        unclipped_depth: bool,
        paraboloid: bool,
        fragment: Option<CasterFragment<'_>>,
    ) -> Casters {
        let pipeline_layout = layout::pipeline_layout(device, "shadow_map caster", &[None, None, Some(caster_layout)]);
        let attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let entry = if fragment.is_some() { "vs_moments" } else { "vs_caster" };
        let targets: [Option<wgpu::ColorTargetState>; 1] = [fragment.as_ref().map(|f| f.format.into())];
        let build = |on_paraboloid: bool, light_facing: Option<wgpu::FrontFace>| {
            let stride = if on_paraboloid { std::mem::size_of::<[f32; 3]>() } else { std::mem::size_of::<GpuVertex>() };
            let constants = [("PARABOLOID", on_paraboloid as u32 as f64)];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(if on_paraboloid { "shadow_map paraboloid caster" } else { "shadow_map caster" }),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                    buffers: &[Some(wgpu::VertexBufferLayout { array_stride: stride as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &attributes })],
                },
                primitive: wgpu::PrimitiveState {
                    front_face: light_facing.unwrap_or(wgpu::FrontFace::Ccw),
                    cull_mode: light_facing.map(|_| wgpu::Face::Back),
                    unclipped_depth: unclipped_depth && !on_paraboloid,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: SHADOW_FORMAT,
                    depth_write_enabled: Some(true),
                    // reversed-Z: nearer is larger
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias,
                }),
                multisample: Default::default(),
                fragment: fragment.as_ref().map(|f| wgpu::FragmentState {
                    module,
                    entry_point: Some(f.entry),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: f.constants, ..Default::default() },
                    targets: &targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        Casters {
            matrix: build(false, None),
            paraboloid: paraboloid.then(|| build(true, None)),
            light_facing: [wgpu::FrontFace::Ccw, wgpu::FrontFace::Cw].map(|winding| build(false, Some(winding))),
        }
    }

    /// The pipeline for closed meshes' triangles that face the light, which wind `winding` in
    /// the face's framebuffer.
    pub fn light_facing(&self, winding: wgpu::FrontFace) -> &wgpu::RenderPipeline {
        &self.light_facing[(winding == wgpu::FrontFace::Cw) as usize]
    }

    /// The pipeline for a light's faces.
    pub fn get(&self, paraboloid: bool) -> &wgpu::RenderPipeline {
        if paraboloid { self.paraboloid.as_ref().expect("built for paraboloid lights") } else { &self.matrix }
    }
}

