//! Filterable shadow maps, VSM (Donnelly & Lauritzen 06) and ESM (Annen et al. 08): the caster
//! pass also writes moments of linear depth into an RG32Float atlas, which a separable box blur
//! (two passes of 2·radius + 1 taps) prefilters before the lookup reads it. Cost per light:
//! two full-atlas blur passes on top of the depth pass; one bilinear (4 loads) lookup per pixel.

use super::pipelines::{CasterFragment, Casters, Layouts};
use bytemuck::{Pod, Zeroable};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;

pub const MOMENTS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;
/// ESM's exponent: sharp enough to keep contact shadows, small enough that exp(c) fits f32.
pub const ESM_C: f32 = 80.0;

/// moments.wgsl, after the constants it shares with Rust and the caster face it draws into
/// (with depth_pass's surfaces, for cut-outs).
pub fn source() -> String {
    [penumbra_gpu::FULLSCREEN_WGSL, &super::gpu::shared_constants(), &crate::depth_pass::source(super::CASTER_FACE), include_str!("moments.wgsl")].join("\n")
}

/// What the moments hold (`MOMENTS_*` in WGSL).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u32)]
pub enum MomentsKind {
    /// (d, d²).
    Vsm = 1,
    /// exp(c·d).
    Esm = 2,
}

impl MomentsKind {
    /// What a texel with no caster holds: the far plane's moments.
    fn clear(self) -> wgpu::Color {
        match self {
            MomentsKind::Vsm => wgpu::Color { r: 1.0, g: 1.0, b: 0.0, a: 0.0 },
            MomentsKind::Esm => wgpu::Color { r: (ESM_C as f64).exp(), g: 0.0, b: 0.0, a: 0.0 },
        }
    }
}

/// `Blur` in moments.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuBlur {
    radius_texels: f32,
    _pad: f32,
    /// The atlas's width and height in texels.
    atlas_texels: [f32; 2],
}

/// The moments atlas (`views[0]`, read by the lookup) and its blur partner (`views[1]`).
pub struct Moments {
    kind: MomentsKind,
    pub casters: Casters,
    blur: [wgpu::RenderPipeline; 2],
    pub views: [wgpu::TextureView; 2],
    /// [atlas → partner, partner → atlas].
    blur_groups: [wgpu::BindGroup; 2],
}

fn moments_texture(device: &wgpu::Device, size: [u32; 2]) -> wgpu::TextureView {
    penumbra_gpu::render_target(device, "shadow_map moments", size, MOMENTS_FORMAT)
}

/// A 1 × 1 moments texture for the lookup's binding when the filter reads no moments.
pub fn placeholder(device: &wgpu::Device) -> wgpu::TextureView {
    moments_texture(device, [1, 1])
}

impl Moments {
    /// `paraboloid`: also caster pipelines for paraboloid faces; `cutouts`: for cut-outs.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        kind: MomentsKind,
        layouts: &Layouts,
        atlas: [u32; 2],
        radius: u32,
        bias: wgpu::DepthBiasState,
        unclipped_depth: bool,
        paraboloid: bool,
        cutouts: bool,
    ) -> Moments {
        let module = penumbra_gpu::shader_module(device, "shadow_map moments", &source());
        let caster_constants = [("MOMENTS", kind as u32 as f64)];
        let fragment = CasterFragment { opaque: "fs_moments", cutout: "fs_moments_cutout", constants: &caster_constants, format: MOMENTS_FORMAT };
        let casters = Casters::new(device, &module, layouts, bias, unclipped_depth, paraboloid, cutouts, Some(fragment));
        let blur_layout = layout::bind_group_layout(device, "shadow_map blur", &[layout::uniform(0, SCREEN), layout::float_texture(1, SCREEN, wgpu::TextureViewDimension::D2)]);
        let blur = [1.0, 0.0].map(|horizontal| {
            penumbra_gpu::fullscreen_pipeline(
                device,
                &penumbra_gpu::Fullscreen {
                    label: "shadow_map blur",
                    module: &module,
                    fragment: "fs_blur",
                    groups: &[Some(&blur_layout)],
                    targets: &[Some(MOMENTS_FORMAT.into())],
                    constants: &[("HORIZONTAL", horizontal)],
                },
            )
        });
        let params = GpuBlur { radius_texels: radius as f32, _pad: 0.0, atlas_texels: [atlas[0] as f32, atlas[1] as f32] };
        let params = penumbra_gpu::uniform_buffer(device, "shadow_map blur", &params);
        let views = [moments_texture(device, atlas), moments_texture(device, atlas)];
        let group = |source: &wgpu::TextureView| {
            layout::bind_group(device, "shadow_map blur", &blur_layout, &[params.as_entire_binding(), wgpu::BindingResource::TextureView(source)])
        };
        let blur_groups = [group(&views[0]), group(&views[1])];
        Moments { kind, casters, blur, views, blur_groups }
    }

    /// The caster pass's colour attachment: the atlas, cleared to the far plane.
    pub fn attachment(&self) -> wgpu::RenderPassColorAttachment<'_> {
        penumbra_gpu::color_attachment(&self.views[0], wgpu::LoadOp::Clear(self.kind.clear()))
    }

    /// One blur pass: `axis` 0 (x, atlas → partner) or 1 (y, partner → atlas).
    pub fn record_blur(&self, encoder: &mut wgpu::CommandEncoder, axis: usize, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let target = &self.views[1 - axis];
        penumbra_gpu::draw_fullscreen(encoder, "shadow_map blur", target, &self.blur[axis], &[Some(&self.blur_groups[axis])], stamps);
    }
}
