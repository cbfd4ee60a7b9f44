//! The render pipelines of `projective_texture`: the light's id pass (opaque meshes, and
//! cut-outs alpha-tested), the translucent casters' transmittance pass, and the projection of
//! both onto the receivers.

use crate::alpha_casters::{Cast, MULTIPLY};
use crate::frame::{VERTEX_ATTRIBUTES, VISIBILITY_FORMAT, visibility_pipeline};
use crate::gpu_scene::GpuVertex;
use crate::technique::FrameResources;
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;

/// Per texel the id (mesh index + 1) of the mesh nearest the light and its depth, bitcast.
pub const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
pub const ID_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Per texel the product of the transmittances of the translucent surfaces nearer the light
/// than its nearest opaque one (S_l's format, which the multiplying blend needs blendable).
pub const TRANSMITTANCE_FORMAT: wgpu::TextureFormat = VISIBILITY_FORMAT;

/// The technique's group-2 layouts.
pub struct Layouts {
    /// The id and transmittance passes: the light's clip_from_world (vertex stage), the scene's
    /// materials and each mesh's transmittance (fragment stage).
    pub ids: wgpu::BindGroupLayout,
    /// The projection pass: the light's projection, its id texture and its transmittance.
    pub lookup: wgpu::BindGroupLayout,
}

impl Layouts {
    pub fn new(device: &wgpu::Device) -> Layouts {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let ids = [layout::uniform(0, wgpu::ShaderStages::VERTEX), layout::storage(1, fragment), layout::storage(2, fragment)];
        let lookup = [layout::uniform(0, SCREEN), layout::uint_texture(1, SCREEN), layout::float_texture(2, SCREEN, wgpu::TextureViewDimension::D2)];
        Layouts {
            ids: layout::bind_group_layout(device, "projective_texture id view", &ids),
            lookup: layout::bind_group_layout(device, "projective_texture lookup", &lookup),
        }
    }
}

pub struct Pipelines {
    /// The light's id pass: both faces drawn (a single-sided quad casts whichever side faces
    /// the light), nearest the light wins; [opaque, cut-out] (alpha-tested, its texture bound).
    pub ids: [Option<wgpu::RenderPipeline>; 2],
    /// Translucent casters into the transmittance texture, depth-tested against the id pass's
    /// depth and multiplied: [uniform, textured]; only the kinds the scene has.
    pub transmittance: [Option<wgpu::RenderPipeline>; 2],
    pub lookup: wgpu::RenderPipeline,
}

/// What a caster pipeline draws: its entry point, overrides, target and depth test. A mesh
/// whose material decides what it casts (`material`) has its texture coordinates and binds its
/// material's texture (group 3); an opaque one reads positions only.
struct CasterPass<'a> {
    label: &'a str,
    fragment: &'a str,
    material: bool,
    constants: &'a [(&'a str, f64)],
    target: wgpu::ColorTargetState,
    depth_write: bool,
}

impl Pipelines {
    /// `lookup_constants`: the lookup's WGSL overrides FILTER, BLUR and TRANSLUCENT; `casts`
    /// what each mesh casts.
    pub fn new(setup: &FrameResources<'_>, lookup_source: &str, ids_source: &str, layouts: &Layouts, lookup_constants: &[(&str, f64)], casts: &[Cast]) -> Pipelines {
        let device = &setup.gpu.device;
        let module = penumbra_gpu::shader_module(device, "projective_texture ids", ids_source);
        let textures = &setup.gpu_scene.textures.layout;
        let has = |wanted: fn(Cast) -> bool| casts.iter().any(|&c| wanted(c));
        let build = |pass: CasterPass| caster_pipeline(device, &module, &layouts.ids, pass.material.then_some(textures), pass);
        let ids = |cutout: bool| CasterPass {
            label: "projective_texture ids",
            fragment: if cutout { "fs_ids_cutout" } else { "fs_ids" },
            material: cutout,
            constants: &[],
            target: ID_FORMAT.into(),
            depth_write: true,
        };
        let transmittance = |textured: bool| CasterPass {
            label: "projective_texture transmittance",
            fragment: "fs_transmittance",
            material: true,
            constants: if textured { &[("TEXTURED", 1.0)] } else { &[] },
            target: wgpu::ColorTargetState { format: TRANSMITTANCE_FORMAT, blend: Some(MULTIPLY), write_mask: wgpu::ColorWrites::ALL },
            depth_write: false,
        };
        Pipelines {
            ids: [has(|c| c == Cast::Opaque).then(|| build(ids(false))), has(|c| c == Cast::Cutout).then(|| build(ids(true)))],
            transmittance: [
                has(|c| matches!(c, Cast::Translucent(_))).then(|| build(transmittance(false))),
                has(|c| c == Cast::TexturedTranslucent).then(|| build(transmittance(true))),
            ],
            lookup: visibility_pipeline(setup, "projective_texture lookup", lookup_source, "fs_project", Some(&layouts.lookup), lookup_constants, None),
        }
    }

    /// The pipeline that draws a mesh casting `cast` in the id pass (`translucent` false) or the
    /// transmittance pass, and whether it binds the mesh's material texture.
    pub fn caster(&self, cast: Cast, translucent: bool) -> Option<(&wgpu::RenderPipeline, bool)> {
        let pipeline = match (cast, translucent) {
            (Cast::Opaque, false) => &self.ids[0],
            (Cast::Cutout, false) => &self.ids[1],
            (Cast::Translucent(_), true) => &self.transmittance[0],
            (Cast::TexturedTranslucent, true) => &self.transmittance[1],
            _ => return None,
        };
        Some((pipeline.as_ref()?, cast != Cast::Opaque))
    }
}

fn caster_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    ids_layout: &wgpu::BindGroupLayout,
    textures: Option<&wgpu::BindGroupLayout>,
    pass: CasterPass,
) -> wgpu::RenderPipeline {
    let pipeline_layout = layout::pipeline_layout(device, pass.label, &[None, None, Some(ids_layout), textures]);
    let positions = wgpu::vertex_attr_array![0 => Float32x3];
    let options = || wgpu::PipelineCompilationOptions { constants: pass.constants, ..Default::default() };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(pass.label),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(if pass.material { "vs_ids_material" } else { "vs_ids" }),
            compilation_options: options(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<GpuVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: if pass.material { &VERTEX_ATTRIBUTES } else { &positions },
            })],
        },
        primitive: wgpu::PrimitiveState { front_face: wgpu::FrontFace::Ccw, cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: ID_DEPTH_FORMAT,
            depth_write_enabled: Some(pass.depth_write),
            // reversed-Z: nearer is larger
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module, entry_point: Some(pass.fragment), compilation_options: options(), targets: &[Some(pass.target)] }),
        multiview_mask: None,
        cache: None,
    })
}
