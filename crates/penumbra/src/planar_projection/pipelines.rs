//! The render pipelines of `planar_projection`: receiver marking, the stencil reset between
//! batches and the projected occluders (one pipeline per kind of caster the scene has), all
//! against the frame's camera depth-stencil.

use crate::alpha_casters::{Cast, MULTIPLY};
use crate::frame::{VERTEX_ATTRIBUTES, VISIBILITY_FORMAT};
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
    /// Occluders through the shadow matrix, by [`Kind`]. Opaque ones (and a cut-out's solid
    /// texels, alpha-tested): S_l = 0 where the stencil holds the receiver's id, and the stencil
    /// then zeroed so every pixel is written once however many projected triangles overlap it
    /// (the front and back of every closed occluder do). Translucent ones multiply S_l by their
    /// transmittance and keep the stencil, so each of their surfaces between the receiver and
    /// the light multiplies once, as the reference's shadow ray does (an opaque one still
    /// zeroes it, before or after). Only the kinds the scene has are built.
    project: [Option<wgpu::RenderPipeline>; 4],
}

/// The projection pipeline a caster takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Opaque,
    Cutout,
    Translucent,
    TexturedTranslucent,
}

impl Kind {
    const ALL: [Kind; 4] = [Kind::Opaque, Kind::Cutout, Kind::Translucent, Kind::TexturedTranslucent];

    fn of(cast: Cast) -> Option<Kind> {
        match cast {
            Cast::Nothing => None,
            Cast::Opaque => Some(Kind::Opaque),
            Cast::Cutout => Some(Kind::Cutout),
            Cast::Translucent(_) => Some(Kind::Translucent),
            Cast::TexturedTranslucent => Some(Kind::TexturedTranslucent),
        }
    }

    /// Its shadow depends on its material (texture coordinates, texture, transmittance): the
    /// `_material` entry points and group 3. Opaque occluders keep the plain ones.
    fn reads_material(self) -> bool {
        self != Kind::Opaque
    }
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
    /// The fragment's overrides (CUTOUT, TRANSLUCENT, TEXTURED) and the output's blend.
    constants: &'a [(&'a str, f64)],
    blend: Option<wgpu::BlendState>,
}

/// What the pipelines are built with: `layout` groups 0 (frame), 1 (light) and 2 (the
/// projections), `textured_layout` those and 3 (the material's texture) for the occluders whose
/// material decides their shadow; `depth_format` the camera depth-stencil's; `casts` what the
/// occluders cast.
pub struct PipelineSetup<'a> {
    pub source: &'a str,
    pub layout: &'a wgpu::PipelineLayout,
    pub textured_layout: &'a wgpu::PipelineLayout,
    pub depth_format: wgpu::TextureFormat,
    pub casts: &'a [Cast],
}

impl Pipelines {
    pub fn new(device: &wgpu::Device, setup: &PipelineSetup<'_>) -> Pipelines {
        let (layout, depth_format) = (setup.layout, setup.depth_format);
        let module = penumbra_gpu::shader_module(device, "planar_projection", setup.source);
        let no_bias = wgpu::DepthBiasState::default();
        use wgpu::{ColorWrites as W, CompareFunction as C, StencilOperation as S};
        let build = |label: &str, vs, fs, color_writes, cull_mode, depth_stencil| {
            pipeline(device, &module, layout, label, Stage { vs, fs, color_writes, cull_mode, depth_stencil, constants: &[], blend: None })
        };
        let project = |kind: Kind| {
            let translucent = matches!(kind, Kind::Translucent | Kind::TexturedTranslucent);
            let flag = |on: bool| on as u32 as f64;
            let constants = [("CUTOUT", flag(kind == Kind::Cutout)), ("TRANSLUCENT", flag(translucent)), ("TEXTURED", flag(kind == Kind::TexturedTranslucent))];
            let stencil = stencil_op(C::Equal, if translucent { S::Keep } else { S::Zero });
            let material = kind.reads_material();
            let stage = Stage {
                vs: if material { "vs_project_material" } else { "vs_project" },
                fs: if material { "fs_project_material" } else { "fs_project" },
                color_writes: W::ALL,
                cull_mode: None,
                depth_stencil: depth_stencil(depth_format, C::GreaterEqual, stencil, SHADOW_DEPTH_BIAS),
                constants: &constants,
                blend: translucent.then_some(MULTIPLY),
            };
            pipeline(device, &module, if material { setup.textured_layout } else { layout }, "planar_projection project", stage)
        };
        let present = |kind: Kind| setup.casts.iter().any(|&c| Kind::of(c) == Some(kind));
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
            project: Kind::ALL.map(|kind| present(kind).then(|| project(kind))),
        }
    }

    /// The projection pipeline of an occluder casting `cast`, and whether its draw binds its
    /// material's texture.
    pub fn project(&self, cast: Cast) -> Option<(&wgpu::RenderPipeline, bool)> {
        let kind = Kind::of(cast)?;
        Some((self.project[kind as usize].as_ref()?, kind.reads_material()))
    }
}

fn pipeline(device: &wgpu::Device, module: &wgpu::ShaderModule, layout: &wgpu::PipelineLayout, label: &str, stage: Stage) -> wgpu::RenderPipeline {
    // Positions only (location 0 of GpuVertex), but where a material decides the shadow; the
    // full-screen passes take no vertex buffer.
    let positions = wgpu::vertex_attr_array![0 => Float32x3];
    let attributes: &[wgpu::VertexAttribute] = if stage.vs == "vs_project_material" { &VERTEX_ATTRIBUTES } else { &positions };
    let vertex_buffer = wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<GpuVertex>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes };
    let buffers = if stage.vs == "vs_fullscreen" { vec![] } else { vec![Some(vertex_buffer)] };
    let targets = [Some(wgpu::ColorTargetState { format: VISIBILITY_FORMAT, blend: stage.blend, write_mask: stage.color_writes })];
    let options = || wgpu::PipelineCompilationOptions { constants: stage.constants, ..Default::default() };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState { module, entry_point: Some(stage.vs), compilation_options: options(), buffers: &buffers },
        primitive: wgpu::PrimitiveState { front_face: wgpu::FrontFace::Ccw, cull_mode: stage.cull_mode, ..Default::default() },
        depth_stencil: Some(stage.depth_stencil),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module, entry_point: Some(stage.fs), compilation_options: options(), targets: &targets }),
        multiview_mask: None,
        cache: None,
    })
}
