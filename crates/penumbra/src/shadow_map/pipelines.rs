//! The render pipelines of `shadow_map`: the caster pass (depth only, from the light) and the
//! screen-space lookup.

use crate::frame::{VISIBILITY_FORMAT, float_texture_entry, uniform_entry};
use crate::gpu_scene::GpuVertex;
use penumbra_gpu::wgpu;

/// Reversed-Z float depth: precision relative to the depth itself (see light_space.rs).
pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct Layouts {
    /// Caster pass group 2: the face's clip_from_world (and, for moments, the light).
    pub caster: wgpu::BindGroupLayout,
    /// Lookup group 2: `ShadowLight`, the depth atlas, the comparison sampler.
    pub lookup: wgpu::BindGroupLayout,
}

impl Layouts {
    pub fn new(device: &wgpu::Device) -> Layouts {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        Layouts {
            caster: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("shadow_map caster"),
                entries: &[wgpu::BindGroupLayoutEntry { visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT, ..uniform_entry(0) }],
            }),
            lookup: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("shadow_map lookup"),
                entries: &[
                    uniform_entry(0),
                    wgpu::BindGroupLayoutEntry {
                        binding: 1,
                        visibility: fragment,
                        ty: wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Depth,
                            view_dimension: wgpu::TextureViewDimension::D2,
                            multisampled: false,
                        },
                        count: None,
                    },
                    wgpu::BindGroupLayoutEntry {
                        binding: 2,
                        visibility: fragment,
                        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                        count: None,
                    },
                    float_texture_entry(3, wgpu::TextureViewDimension::D2),
                ],
            }),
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
}

impl Casters {
    /// Both faces drawn (a closed room's walls and single-sided quads cast whichever side faces
    /// the light), depth clamped instead of clipped when `unclipped_depth`, except on
    /// paraboloids, whose vertex shader culls what lies behind the face by depth clipping.
    /// The paraboloid pipeline reads tessellated position-only vertices (tessellate.rs).
    /// With a `fragment` (moments.wgsl) the vertex entry point is `vs_moments`, else the
    /// depth-only `vs_caster` (caster.wgsl).
    pub fn new(
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        layout: &wgpu::BindGroupLayout,
        bias: wgpu::DepthBiasState,
        unclipped_depth: bool,
        paraboloid: bool,
        fragment: Option<CasterFragment<'_>>,
    ) -> Casters {
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow_map caster"),
            bind_group_layouts: &[None, None, Some(layout)],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let entry = if fragment.is_some() { "vs_moments" } else { "vs_caster" };
        let targets: [Option<wgpu::ColorTargetState>; 1] = [fragment.as_ref().map(|f| f.format.into())];
        let build = |on_paraboloid: bool| {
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
                primitive: wgpu::PrimitiveState { cull_mode: None, unclipped_depth: unclipped_depth && !on_paraboloid, ..Default::default() },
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
        Casters { matrix: build(false), paraboloid: paraboloid.then(|| build(true)) }
    }

    /// The pipeline for a light's faces.
    pub fn get(&self, paraboloid: bool) -> &wgpu::RenderPipeline {
        if paraboloid { self.paraboloid.as_ref().expect("built for paraboloid lights") } else { &self.matrix }
    }
}

/// The full-screen lookup (`fs_visibility`) or debug pass (`fs_debug`) with the filter's
/// override constants.
pub fn lookup(device: &wgpu::Device, source: &str, entry: &str, layouts: &[Option<&wgpu::BindGroupLayout>], constants: &[(&str, f64)]) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("shadow_map lookup"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shadow_map lookup"),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    let options = wgpu::PipelineCompilationOptions { constants, ..Default::default() };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow_map lookup"),
        layout: Some(&layout),
        vertex: wgpu::VertexState { module: &module, entry_point: Some("vs_fullscreen"), compilation_options: Default::default(), buffers: &[] },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(entry),
            compilation_options: options,
            targets: &[Some(VISIBILITY_FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}
