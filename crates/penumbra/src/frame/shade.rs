//! The shading pass: sums every light's unshadowed Lambertian contribution weighted by S_l, and
//! the ambient sky's weighted by AO.

use super::{FrameBindings, FrameTargets, RADIANCE_FORMAT};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::{GpuContext, PassTimestamps};

pub fn source() -> String {
    crate::shaders::screen_space_source(include_str!("shade.wgsl"))
}

pub struct ShadePass {
    pipeline: wgpu::RenderPipeline,
    visibility_group: wgpu::BindGroup,
    radiance_view: wgpu::TextureView,
}

impl ShadePass {
    pub fn new(gpu: &GpuContext, scene: &penumbra_scene::Scene, gpu_scene: &crate::gpu_scene::GpuScene, bindings: &FrameBindings, targets: &FrameTargets) -> ShadePass {
        let device = &gpu.device;
        let entries = [layout::float_texture(0, SCREEN, wgpu::TextureViewDimension::D2Array), layout::float_texture(1, SCREEN, wgpu::TextureViewDimension::D2)];
        let layout = layout::bind_group_layout(device, "shade group 1: S_l and AO", &entries);
        let view = targets.visibility.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });
        let resources = [wgpu::BindingResource::TextureView(&view), wgpu::BindingResource::TextureView(&targets.ambient_occlusion_view)];
        let visibility_group = layout::bind_group(device, "shade group 1: S_l and AO", &layout, &resources);
        let module = penumbra_gpu::shader_module(device, "shade", &source());
        let pipeline = penumbra_gpu::fullscreen_pipeline(
            device,
            &penumbra_gpu::Fullscreen {
                label: "shade",
                module: &module,
                fragment: "fs_shade",
                groups: &[Some(&bindings.frame_layout), Some(&layout)],
                targets: &[Some(RADIANCE_FORMAT.into())],
                // Only the scene's light kinds: a masked SIMD rasteriser (llvmpipe) would run the
                // others' code too (plane-sphere at 1080p: 171 → 54 ms).
                constants: &[super::light_kinds(scene), ("HAS_EMISSION", gpu_scene.has_emission as u32 as f64)],
            },
        );
        ShadePass { pipeline, visibility_group, radiance_view: targets.radiance.create_view(&Default::default()) }
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, bindings: &FrameBindings, stamps: Option<PassTimestamps<'_>>) {
        let groups = [Some(&bindings.frame_group), Some(&self.visibility_group)];
        penumbra_gpu::draw_fullscreen(encoder, "shade", &self.radiance_view, &self.pipeline, &groups, stamps);
    }
}
