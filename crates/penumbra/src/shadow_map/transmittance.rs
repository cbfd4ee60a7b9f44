//! Translucent casters (`Blend` materials, `Coverage::Translucent`): a transmittance map beside
//! the depth atlas, in its layout (every face of the light at the same texels). After a light's
//! caster pass, two passes over its translucent casters only (both faces: a ray through a
//! closed translucent mesh crosses it twice, and the reference multiplies both):
//!
//! 1. *nearest*: their depth, depth only, into a second depth atlas (the nearest translucent
//!    surface per texel);
//! 2. *product*: each of their fragments nearer the light than the opaque depth (the atlas
//!    attached read-only, the caster pass's own test and bias) multiplies an R16Float atlas
//!    cleared to 1 by its 1 − alpha (blending dst · src, so the order of drawing does not
//!    matter): the transmittance of the translucent surfaces between the light and the first
//!    opaque one, as the reference's shadow rays multiply it.
//!
//! The lookup (lookup.wgsl, `translucent`) multiplies each depth tap that finds the receiver lit
//! by the product at that texel, where the receiver lies behind the nearest translucent surface
//! there, and by 1 where it lies in front (a box standing on a pane, the pane's far side in a
//! filter kernel's texels beside the box): every filter, warp, cube and paraboloid reads it per
//! tap, the moments (VSM, ESM) at the receiver's own texel. So the product in the receiver's own
//! texel is exact (its surfaces are those in front of the first opaque surface there, which a
//! lit receiver is); a kernel's other texels hold the product in front of *their* opaque
//! surface, which differs only where a second translucent surface lies between the receiver and
//! that surface (a receiver between two panes, near its shadow's edge: a texel-wide band of
//! the farther pane's product).
//!
//! Why a map and not stochastic transparency (Enderton et al. 2010, translucent fragments
//! discarded at random in the depth pass): its shadow is only right on average over a filter
//! kernel, so a hard or PCF 4 map shows noise of ±√(T(1 − T)/taps), and it would change the
//! depth map every filter reads; the map is exact per texel and leaves the depth map alone.
//!
//! Scenes without translucent casters get none of it: no pass, no atlas (1 × 1 placeholders
//! fill the lookup's bindings), and the lookup compiles without its code (`TRANSMITTANCE`).
//! Cost with them: two passes over the translucent casters, 6 bytes a texel (an R16Float and a
//! Depth32Float atlas), and in the lookup two more reads per depth read.

use super::atlas::Atlas;
use super::casters::LightCasters;
use super::pipelines::{CasterKind, Layouts, caster_pipeline};
use crate::depth_pass;
use crate::gpu_scene::GpuScene;
use penumbra_gpu::wgpu;

/// The product: 11 bits of mantissa, far below what S_l is compared at, and blendable
/// everywhere (R32Float blending is an optional feature).
pub const TRANSMITTANCE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;

/// What the product pass's blending keeps: dst · src.
const MULTIPLY: wgpu::BlendComponent = wgpu::BlendComponent { src_factor: wgpu::BlendFactor::Zero, dst_factor: wgpu::BlendFactor::Src, operation: wgpu::BlendOperation::Add };

/// The two atlases and the pipelines that draw them.
pub struct Transmittance {
    /// Through each face's matrix and onto paraboloids: the nearest translucent depth, and
    /// the product.
    nearest: [Option<wgpu::RenderPipeline>; 2],
    product: [Option<wgpu::RenderPipeline>; 2],
    pub product_view: wgpu::TextureView,
    pub nearest_view: wgpu::TextureView,
}

impl Transmittance {
    /// For an `atlas` the size of the depth atlas; `module` is the caster module (with
    /// transmittance.wgsl), `bias` and `unclipped_depth` the caster pass's own; `paraboloid`: a
    /// light has paraboloid faces.
    pub fn new(device: &wgpu::Device, module: &wgpu::ShaderModule, layouts: &Layouts, atlas: &Atlas, bias: wgpu::DepthBiasState, unclipped_depth: bool, paraboloid: bool) -> Transmittance {
        let targets = [Some(wgpu::ColorTargetState {
            format: TRANSMITTANCE_FORMAT,
            blend: Some(wgpu::BlendState { color: MULTIPLY, alpha: MULTIPLY }),
            write_mask: wgpu::ColorWrites::RED,
        })];
        let nearest = |on_paraboloid: bool| caster_pipeline(device, layouts, module, CasterKind::new(on_paraboloid, false), "vs_depth", None, &[], depth_pass::depth_test(bias, true), unclipped_depth);
        let product = |on_paraboloid: bool| {
            let fragment = Some(("fs_transmittance", &targets[..]));
            caster_pipeline(device, layouts, module, CasterKind::new(on_paraboloid, true), "vs_surface", fragment, &[], depth_pass::depth_test(bias, false), unclipped_depth)
        };
        Transmittance {
            nearest: [Some(nearest(false)), paraboloid.then(|| nearest(true))],
            product: [Some(product(false)), paraboloid.then(|| product(true))],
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

    /// Pass 2: the product of the translucent casters in front of the opaque depth in
    /// `atlas_view` (drawn by the caster pass just before).
    #[allow(clippy::too_many_arguments)]
    pub fn record_product(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        casters: &LightCasters,
        gpu_scene: &GpuScene,
        atlas_view: &wgpu::TextureView,
        face_texels: u32,
        stamps: Option<penumbra_gpu::PassTimestamps<'_>>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_map transmittance"),
            // Nothing in the way lets everything through.
            color_attachments: &[Some(penumbra_gpu::color_attachment(&self.product_view, wgpu::LoadOp::Clear(wgpu::Color::WHITE)))],
            depth_stencil_attachment: Some(depth_pass::read_only(atlas_view)),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let pipeline = self.product[casters.paraboloid() as usize].as_ref().expect("built for the scene's lights");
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
