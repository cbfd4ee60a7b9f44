//! S_l's local term, applied when S_l is read back (`fs_facing` in facing.wgsl): S_l = 0
//! where the light cannot reach the front of the surface, for every technique, so a technique
//! need not test it (`none` is then a clear). Not part of a timed frame: shading needs no such
//! step, since the unshadowed irradiance is 0 at those pixels.

use super::{FrameBindings, FrameTargets, VISIBILITY_FORMAT};
use crate::Error;
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::{GpuContext, wgpu};

pub fn source() -> String {
    crate::shaders::screen_space_source(include_str!("facing.wgsl"))
}

/// S_l of every light with the local term applied, one `Vec` per light.
pub fn read_visibility(gpu: &GpuContext, targets: &FrameTargets, bindings: &FrameBindings, lights: usize) -> Result<Vec<Vec<f32>>, Error> {
    let device = &gpu.device;
    let layer_layout = layout::bind_group_layout(device, "facing S_l", &[layout::float_texture(0, SCREEN, wgpu::TextureViewDimension::D2)]);
    let module = penumbra_gpu::shader_module(device, "facing", &bindings.light_source(&source()));
    let pipeline = penumbra_gpu::fullscreen_pipeline(
        device,
        &penumbra_gpu::Fullscreen {
            label: "facing",
            module: &module,
            fragment: "fs_facing",
            groups: &[Some(&bindings.frame_layout), Some(&bindings.light_layout), Some(&layer_layout)],
            targets: &[Some(VISIBILITY_FORMAT.into())],
            constants: &[],
        },
    );
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
    let output = penumbra_gpu::texture_2d(device, "facing S_l", [targets.width, targets.height], 1, VISIBILITY_FORMAT, usage);
    let output_view = output.create_view(&Default::default());
    (0..lights)
        .map(|l| {
            let layer = layout::bind_group(device, "facing S_l", &layer_layout, &[wgpu::BindingResource::TextureView(&targets.visibility_layers[l])]);
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("facing") });
            let groups = [Some(&bindings.frame_group), Some(&bindings.light_groups[l]), Some(&layer)];
            penumbra_gpu::draw_fullscreen(&mut encoder, "facing", &output_view, &pipeline, &groups, None);
            gpu.queue.submit([encoder.finish()]);
            Ok(penumbra_gpu::read_f32_layer(gpu, &output, 0, 1)?)
        })
        .collect()
}
