//! Translucent casters (`Blend` materials, `Coverage::Translucent`): a transmittance map beside
//! the depth atlas, in its layout (every face of the light at the same texels). After a light's
//! caster pass, three passes over its translucent casters only (both faces: a ray through a
//! closed translucent mesh crosses it twice, and the reference multiplies both):
//!
//! 1. *nearest*: their depth, depth only, into a second depth atlas: the nearest translucent
//!    surface per texel;
//! 2. *transmittance*: each of their fragments nearer the light than the opaque depth (the
//!    atlas attached read-only, the caster pass's own test and bias) multiplies the red channel
//!    of an Rg16Float atlas cleared to 1 by its 1 − alpha (blending dst · src, so the order of
//!    drawing does not matter): the transmittance of every translucent surface between the
//!    light and the first opaque one, as the reference's shadow rays multiply it;
//! 3. *nearest layer*: the same into the green channel for the fragments at the nearest depth
//!    (pass 1's atlas read-only, `GreaterEqual`: the same triangles through the same `@invariant`
//!    transform and bias land on the same depth): the nearest translucent layer's alone.
//!
//! The lookup (lookup.wgsl, `through_translucent`) multiplies each depth tap that finds the
//! receiver lit by 1 where the receiver lies in front of the nearest translucent surface there
//! (a box standing on a pane, nearer the light: at the box top's edge a filter kernel reaches
//! texels whose opaque surface is the ground behind the pane; the nearest pane itself, as a
//! receiver in a translucent layer of the frame), else by what lies in front of it: for the
//! frame's opaque surfaces every translucent surface in front of the opaque depth (red), for
//! the translucent layers the frame peels (`begin_translucent_layer`) the nearest layer (green),
//! which a translucent receiver behind it lies just behind. Every filter, warp, cube and
//! paraboloid reads it per depth tap, the moments (VSM, ESM) and the hardware 2 × 2 filter at
//! the receiver's own texel. What is exact: an opaque receiver's own texel (its translucent
//! surfaces are those in front of the first opaque surface there, which a lit receiver is),
//! and translucent receivers in the first two layers along the light. What is not: a filter
//! kernel's other texels hold the product in front of *their* opaque surface, which differs
//! where a translucent surface lies between the receiver and that surface (a box between two
//! panes, at its shadow's edge: a texel-wide band darkened by the farther pane), and a third
//! translucent layer along the light gets the first layer's transmittance alone.
//!
//! Why a map and not stochastic transparency (Enderton et al. 2010, translucent fragments
//! discarded at random in the depth pass): its shadow is only right on average over a filter
//! kernel, so a hard or PCF 4 map shows noise of ±√(T(1 − T)/taps), and it would change the
//! depth map every filter reads; the map is exact per texel and leaves the depth map alone.
//!
//! Scenes without translucent casters get none of it: no pass, no atlas (1 × 1 placeholders
//! fill the lookup's bindings), and the lookup compiles without its code (`TRANSMITTANCE`).
//! Cost with them: three passes over the translucent casters, 8 bytes a texel (an Rg16Float
//! and a Depth32Float atlas), and in the lookup two more reads per depth read.

use super::atlas::Atlas;
use super::casters::LightCasters;
use super::pipelines::{CasterKind, Layouts, caster_pipeline};
use crate::depth_pass;
use crate::gpu_scene::GpuScene;
use penumbra_gpu::wgpu;

/// The products (red: in front of the opaque depth, green: the nearest layer's): 11 bits of
/// mantissa, far below what S_l is compared at, and blendable everywhere (32-bit float blending
/// is an optional feature).
pub const TRANSMITTANCE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg16Float;

/// What the product pass's blending keeps: dst · src.
const MULTIPLY: wgpu::BlendComponent = wgpu::BlendComponent { src_factor: wgpu::BlendFactor::Zero, dst_factor: wgpu::BlendFactor::Src, operation: wgpu::BlendOperation::Add };

/// The two atlases and the pipelines that draw them.
pub struct Transmittance {
    /// Through each face's matrix and onto paraboloids: passes 1, 2 and 3.
    nearest: [Option<wgpu::RenderPipeline>; 2],
    product: [Option<wgpu::RenderPipeline>; 2],
    nearest_layer: [Option<wgpu::RenderPipeline>; 2],
    pub product_view: wgpu::TextureView,
    pub nearest_view: wgpu::TextureView,
}

impl Transmittance {
    /// For an `atlas` the size of the depth atlas; `module` is the caster module (with
    /// transmittance.wgsl), `bias` and `unclipped_depth` the caster pass's own; `paraboloid`: a
    /// light has paraboloid faces.
    pub fn new(device: &wgpu::Device, module: &wgpu::ShaderModule, layouts: &Layouts, atlas: &Atlas, bias: wgpu::DepthBiasState, unclipped_depth: bool, paraboloid: bool) -> Transmittance {
        let nearest = |on_paraboloid: bool| caster_pipeline(device, layouts, module, CasterKind::new(on_paraboloid, false), "vs_depth", None, &[], depth_pass::depth_test(bias, true), unclipped_depth);
        // Red: every fragment in front of the opaque depth; green: those at the nearest depth.
        let product = |on_paraboloid: bool, write_mask: wgpu::ColorWrites, compare: wgpu::CompareFunction| {
            let targets = [Some(wgpu::ColorTargetState { format: TRANSMITTANCE_FORMAT, blend: Some(wgpu::BlendState { color: MULTIPLY, alpha: MULTIPLY }), write_mask })];
            let depth = wgpu::DepthStencilState { depth_compare: Some(compare), ..depth_pass::depth_test(bias, false) };
            caster_pipeline(device, layouts, module, CasterKind::new(on_paraboloid, true), "vs_surface", Some(("fs_transmittance", &targets[..])), &[], depth, unclipped_depth)
        };
        let (all, layer) = ((wgpu::ColorWrites::RED, wgpu::CompareFunction::Greater), (wgpu::ColorWrites::GREEN, wgpu::CompareFunction::GreaterEqual));
        Transmittance {
            nearest: [Some(nearest(false)), paraboloid.then(|| nearest(true))],
            product: [Some(product(false, all.0, all.1)), paraboloid.then(|| product(true, all.0, all.1))],
            nearest_layer: [Some(product(false, layer.0, layer.1)), paraboloid.then(|| product(true, layer.0, layer.1))],
            product_view: penumbra_gpu::render_target(device, "shadow_map transmittance", atlas.size, TRANSMITTANCE_FORMAT),
            nearest_view: penumbra_gpu::render_target(device, "shadow_map nearest translucent depth", atlas.size, depth_pass::DEPTH_FORMAT),
        }
    }

    /// Pass 1: the nearest translucent depth of every face of `casters`.
    pub fn record_nearest(&self, encoder: &mut wgpu::CommandEncoder, casters: &LightCasters, gpu_scene: &GpuScene, face_texels: u32, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_map nearest translucent"),
            color_attachments: &[],
            depth_stencil_attachment: Some(depth_pass::cleared(&self.nearest_view, wgpu::StoreOp::Store)),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let pipeline = self.nearest[casters.paraboloid() as usize].as_ref().expect("built for the scene's lights");
        casters.record_translucent(&mut pass, gpu_scene, face_texels, pipeline);
    }

    /// Pass 2 (`nearest_layer` false) into the cleared map, the product of the translucent
    /// casters in front of the opaque depth in `atlas_view` (the caster pass's), or pass 3 over
    /// it, the nearest layer's (in front of pass 1's depth).
    #[allow(clippy::too_many_arguments)]
    pub fn record_product(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        casters: &LightCasters,
        gpu_scene: &GpuScene,
        atlas_view: &wgpu::TextureView,
        face_texels: u32,
        nearest_layer: bool,
        stamps: Option<penumbra_gpu::PassTimestamps<'_>>,
    ) {
        // Nothing in the way lets everything through.
        let load = if nearest_layer { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(wgpu::Color::WHITE) };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(if nearest_layer { "shadow_map nearest layer's transmittance" } else { "shadow_map transmittance" }),
            color_attachments: &[Some(penumbra_gpu::color_attachment(&self.product_view, load))],
            depth_stencil_attachment: Some(depth_pass::read_only(if nearest_layer { &self.nearest_view } else { atlas_view })),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let pipelines = if nearest_layer { &self.nearest_layer } else { &self.product };
        let pipeline = pipelines[casters.paraboloid() as usize].as_ref().expect("built for the scene's lights");
        casters.record_translucent(&mut pass, gpu_scene, face_texels, pipeline);
    }
}

/// 1 × 1 stand-ins for the lookup's transmittance bindings when the scene has no translucent
/// caster (its pipeline then never reads them): the product and the nearest depth.
pub fn placeholders(device: &wgpu::Device) -> [wgpu::TextureView; 2] {
    [
        penumbra_gpu::render_target(device, "shadow_map no transmittance", [1, 1], TRANSMITTANCE_FORMAT),
        penumbra_gpu::render_target(device, "shadow_map no translucent depth", [1, 1], depth_pass::DEPTH_FORMAT),
    ]
}
