//! Filterable shadow maps, VSM (Donnelly & Lauritzen 06) and ESM (Annen et al. 08): the caster
//! pass also writes moments of linear depth into an RG32Float atlas, which a separable box blur
//! (two passes of 2·radius + 1 taps) prefilters before the lookup reads it. Cost per light:
//! two full-atlas blur passes on top of the depth pass; one bilinear (4 loads) lookup per pixel.

use super::pipelines::{CasterFragment, Casters};
use crate::frame::{float_texture_entry, uniform_entry};
use penumbra_gpu::wgpu::{self, util::DeviceExt};

pub const MOMENTS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;
const SOURCE: &str = concat!(include_str!("moments.wgsl"), "\n", include_str!("paraboloid.wgsl"));
/// ESM's exponent: sharp enough to keep contact shadows, small enough that exp(c) fits f32.
pub const ESM_C: f32 = 80.0;

pub fn source() -> &'static str {
    SOURCE
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Vsm,
    Esm,
}

impl Kind {
    /// What a texel with no caster holds: the far plane's moments.
    fn clear(self) -> wgpu::Color {
        match self {
            Kind::Vsm => wgpu::Color { r: 1.0, g: 1.0, b: 0.0, a: 0.0 },
            Kind::Esm => wgpu::Color { r: (ESM_C as f64).exp(), g: 0.0, b: 0.0, a: 0.0 },
        }
    }
}

/// The moments atlas (`views[0]`, read by the lookup) and its blur partner (`views[1]`).
pub struct Moments {
    kind: Kind,
    pub casters: Casters,
    blur: [wgpu::RenderPipeline; 2],
    pub views: [wgpu::TextureView; 2],
    /// [atlas → partner, partner → atlas].
    blur_groups: [wgpu::BindGroup; 2],
}

fn moments_texture(device: &wgpu::Device, size: [u32; 2]) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow_map moments"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: MOMENTS_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

/// A 1 × 1 moments texture for the lookup's binding when the filter reads no moments.
pub fn placeholder(device: &wgpu::Device) -> wgpu::TextureView {
    moments_texture(device, [1, 1])
}

impl Moments {
    /// `paraboloid`: also a caster pipeline for paraboloid faces.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        kind: Kind,
        caster_layout: &wgpu::BindGroupLayout,
        atlas: [u32; 2],
        radius: u32,
        bias: wgpu::DepthBiasState,
        unclipped_depth: bool,
        paraboloid: bool,
    ) -> Moments {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("shadow_map moments"), source: wgpu::ShaderSource::Wgsl(SOURCE.into()) });
        let moments = match kind {
            Kind::Vsm => 1.0,
            Kind::Esm => 2.0,
        };
        let caster_constants = [("MOMENTS", moments), ("ESM_C", ESM_C as f64)];
        let fragment = CasterFragment { entry: "fs_moments", constants: &caster_constants, format: MOMENTS_FORMAT };
        let casters = Casters::new(device, &module, caster_layout, bias, unclipped_depth, paraboloid, Some(fragment));
        let blur_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow_map blur"),
            entries: &[uniform_entry(0), float_texture_entry(1, wgpu::TextureViewDimension::D2)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow_map blur"),
            bind_group_layouts: &[Some(&blur_layout)],
            immediate_size: 0,
        });
        let blur = [1.0, 0.0].map(|horizontal| {
            let constants = [("HORIZONTAL", horizontal)];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("shadow_map blur"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState { module: &module, entry_point: Some("vs_blur"), compilation_options: Default::default(), buffers: &[] },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_blur"),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                    targets: &[Some(MOMENTS_FORMAT.into())],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
        let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("shadow_map blur"),
            contents: bytemuck::cast_slice(&[radius as f32, atlas[0] as f32, atlas[1] as f32, 0.0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let views = [moments_texture(device, atlas), moments_texture(device, atlas)];
        let group = |source: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shadow_map blur"),
                layout: &blur_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(source) },
                ],
            })
        };
        let blur_groups = [group(&views[0]), group(&views[1])];
        Moments { kind, casters, blur, views, blur_groups }
    }

    /// The caster pass's colour attachment: the atlas, cleared to the far plane.
    pub fn attachment(&self) -> wgpu::RenderPassColorAttachment<'_> {
        wgpu::RenderPassColorAttachment {
            view: &self.views[0],
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(self.kind.clear()), store: wgpu::StoreOp::Store },
        }
    }

    /// One blur pass: `axis` 0 (x, atlas → partner) or 1 (y, partner → atlas).
    pub fn record_blur(&self, encoder: &mut wgpu::CommandEncoder, axis: usize, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let target = &self.views[1 - axis];
        let mut pass = crate::frame::color_pass(encoder, "shadow_map blur", target, wgpu::Color::BLACK, stamps);
        pass.set_pipeline(&self.blur[axis]);
        pass.set_bind_group(0, &self.blur_groups[axis], &[]);
        pass.draw(0..3, 0..1);
    }
}
