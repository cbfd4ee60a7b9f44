//! Reversed-Z depth passes over the scene's surfaces, with cut-outs: what shadow_map's caster
//! passes and layered_attenuation's sample depth images share (and radiosity's hemicube, over
//! its own vertices: the format, the test and the cleared attachment). A pass's module composes
//! [`source`]: common/material.wgsl, its own `fn depth_clip(ws_position) -> vec4<f32>` (its
//! view) and surface.wgsl, whose `vs_depth` draws opaque meshes without a fragment shader (on
//! llvmpipe a fragment shader costs even where it writes nothing) and whose `vs_surface` +
//! `fs_cutout` discard a cut-out's holes by the G-buffer's rule (`cutout_covers`: level 0, the
//! CPU lookup's), with the material's texture bound at group 3.
//!
//! What a mesh is to such a pass is its material's coverage ([`Surface`]): opaque meshes are
//! drawn depth only, cut-outs alpha-tested, translucent meshes are the pass's to handle
//! (shadow_map draws them into its transmittance map), invisible ones are never drawn.

use crate::gpu_scene::{GpuScene, GpuVertex, MaterialTextures, MeshDraw};
use penumbra_gpu::wgpu;
use penumbra_scene::Coverage;
use std::ops::Range;

/// Reversed-Z float depth: precision relative to the depth itself.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A depth pass's module: the materials, the pass's own source (which defines `depth_clip`
/// and its view at group 2 binding 0), then surface.wgsl.
pub fn source(own: &str) -> String {
    [crate::shaders::MATERIAL, own, include_str!("surface.wgsl")].join("\n")
}

/// What a mesh is to a depth pass, by its material's coverage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// Blocks everywhere: depth only.
    Opaque,
    /// Blocks where its alpha reaches the cutoff: `fs_cutout` with the material's texture.
    Cutout { material: u32 },
    /// Lets part of the light through.
    Translucent { material: u32 },
}

impl Surface {
    /// What mesh `draw` is; `None` for an invisible one, which no pass draws.
    pub fn of(draw: &MeshDraw) -> Option<Surface> {
        match draw.coverage {
            Coverage::Opaque => Some(Surface::Opaque),
            Coverage::Cutout => Some(Surface::Cutout { material: draw.material }),
            Coverage::Translucent => Some(Surface::Translucent { material: draw.material }),
            Coverage::Invisible => None,
        }
    }

    /// The material whose texture and factors its draws read.
    pub fn material(self) -> Option<u32> {
        match self {
            Surface::Opaque => None,
            Surface::Cutout { material } | Surface::Translucent { material } => Some(material),
        }
    }
}

/// A run of an index buffer drawn alike.
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    pub indices: Range<u32>,
    pub surface: Surface,
}

/// Appends `draw` to `draws`, merged into the last one when it continues it with the same
/// surface (and so the same material).
pub fn push(draws: &mut Vec<Draw>, draw: Draw) {
    match draws.last_mut() {
        Some(last) if last.indices.end == draw.indices.start && last.surface == draw.surface => last.indices.end = draw.indices.end,
        _ if draw.indices.is_empty() => {}
        _ => draws.push(draw),
    }
}

/// Every mesh of the scene's index buffer but `excluded` (a light's own emitter) and the
/// invisible ones, in index order, alike neighbours merged (GpuScene lays meshes out by
/// coverage and material, so there are few).
pub fn scene_draws(gpu_scene: &GpuScene, excluded: Option<usize>) -> Vec<Draw> {
    let mut meshes: Vec<(usize, &MeshDraw)> = gpu_scene.mesh_indices.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).collect();
    meshes.sort_by_key(|(_, d)| d.indices.start);
    let mut draws = Vec::new();
    for (_, mesh) in meshes {
        if let Some(surface) = Surface::of(mesh) {
            push(&mut draws, Draw { indices: mesh.indices.clone(), surface });
        }
    }
    draws
}

/// The depth test: reversed-Z, nearer is larger. `write` false: a pass that tests against a
/// depth drawn before it (attached with [`read_only`]).
pub fn depth_test(bias: wgpu::DepthBiasState, write: bool) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(wgpu::CompareFunction::Greater),
        stencil: Default::default(),
        bias,
    }
}

/// The depth attachment cleared to the far plane (reversed-Z: 0), kept or discarded after the
/// pass by `store`.
pub fn cleared(view: &wgpu::TextureView, store: wgpu::StoreOp) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment { view, depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store }), stencil_ops: None }
}

/// The depth attachment as a read-only test (no depth operations).
pub fn read_only(view: &wgpu::TextureView) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment { view, depth_ops: None, stencil_ops: None }
}

/// What a depth pipeline reads of its vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vertices {
    /// The positions of the scene's vertex buffer (`GpuVertex`).
    ScenePositions,
    /// The positions and material texture coordinates of the scene's vertex buffer.
    SceneSurfaces,
    /// Positions alone, `[f32; 3]` a vertex (shadow_map's paraboloid tessellation).
    Positions,
    /// Positions at slot 0 and texture coordinates, `[f32; 2]`, at slot 1.
    PositionsAndUvs,
}

/// One depth pipeline: both faces are drawn unless `primitive` culls.
pub struct DepthPipeline<'a> {
    pub label: &'a str,
    pub layout: &'a wgpu::PipelineLayout,
    pub module: &'a wgpu::ShaderModule,
    /// `vs_depth`, `vs_surface` or the module's own, with the module's override constants.
    pub vertex: &'a str,
    pub vertices: Vertices,
    pub constants: &'a [(&'a str, f64)],
    pub primitive: wgpu::PrimitiveState,
    pub depth: wgpu::DepthStencilState,
    /// The fragment entry point and its colour targets; `None`: depth only, no fragment shader.
    pub fragment: Option<(&'a str, &'a [Option<wgpu::ColorTargetState>])>,
}

pub fn pipeline(device: &wgpu::Device, p: &DepthPipeline<'_>) -> wgpu::RenderPipeline {
    let position = wgpu::vertex_attr_array![0 => Float32x3];
    let surface = [position[0], wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x2, offset: std::mem::offset_of!(GpuVertex, uv) as u64, shader_location: 4 }];
    let uv = [wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x2, offset: 0, shader_location: 4 }];
    let buffer = |array_stride: usize, attributes| Some(wgpu::VertexBufferLayout { array_stride: array_stride as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes });
    let scene = std::mem::size_of::<GpuVertex>();
    let buffers = match p.vertices {
        Vertices::ScenePositions => vec![buffer(scene, &position[..])],
        Vertices::SceneSurfaces => vec![buffer(scene, &surface[..])],
        Vertices::Positions => vec![buffer(std::mem::size_of::<[f32; 3]>(), &position[..])],
        Vertices::PositionsAndUvs => vec![buffer(std::mem::size_of::<[f32; 3]>(), &position[..]), buffer(std::mem::size_of::<[f32; 2]>(), &uv[..])],
    };
    let options = || wgpu::PipelineCompilationOptions { constants: p.constants, ..Default::default() };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(p.label),
        layout: Some(p.layout),
        vertex: wgpu::VertexState { module: p.module, entry_point: Some(p.vertex), compilation_options: options(), buffers: &buffers },
        primitive: p.primitive,
        depth_stencil: Some(p.depth.clone()),
        multisample: Default::default(),
        fragment: p.fragment.map(|(entry, targets)| wgpu::FragmentState { module: p.module, entry_point: Some(entry), compilation_options: options(), targets }),
        multiview_mask: None,
        cache: None,
    })
}

/// Records `draws`, each with `pipeline(surface)`: a material surface's texture bound at group
/// 3 and its material index passed as the draw's instance (`vs_surface` reads it).
pub fn record<'p>(pass: &mut wgpu::RenderPass<'_>, draws: &[Draw], textures: &MaterialTextures, pipeline: impl Fn(Surface) -> &'p wgpu::RenderPipeline) {
    let mut current: Option<&wgpu::RenderPipeline> = None;
    for draw in draws {
        let p = pipeline(draw.surface);
        if !current.is_some_and(|c| std::ptr::eq(c, p)) {
            pass.set_pipeline(p);
            current = Some(p);
        }
        let material = draw.surface.material().unwrap_or(0);
        if draw.surface != Surface::Opaque {
            pass.set_bind_group(3, &textures.groups[material as usize], &[]);
        }
        pass.draw_indexed(draw.indices.clone(), 0, material..material + 1);
    }
}
