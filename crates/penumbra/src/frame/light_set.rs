//! A light set: this frame's geometry, camera and G-buffer under another list of lights, so
//! that a technique can run another technique for lights the scene does not have (`multi_point`
//! runs a shadow map or shadow volumes for every point light it puts on an area light).
//!
//! The set shares the frame's G-buffer, camera depth-stencil and vertex buffers (the G-buffer
//! pass is not repeated); it has its own lights (in storage buffers, [`LightBinding`]), frame
//! uniform (with its light count) and S_l layers, fewer than its lights
//! ([`FrameTargets::sharing_gbuffer`]). The sets live in the renderer's arena, as long as the
//! renderer, so that a technique built over one can borrow it like it borrows the frame.

use super::{FrameBindings, FrameTargets, GpuFrame, LightBinding};
use crate::Error;
use crate::gpu_scene::GpuScene;
use crate::technique::{FrameResources, TechniqueDesc};
use penumbra_scene::{Light, Scene};

/// What a light set owns; [`FrameResources::with_lights`] makes one.
pub struct LightSet {
    pub scene: Scene,
    pub gpu_scene: GpuScene,
    pub targets: FrameTargets,
    pub bindings: FrameBindings,
}

impl<'a> FrameResources<'a> {
    /// The resources a technique `desc` sees when it is built over this frame with `lights`
    /// instead of the scene's, `slots` S_l layers in turn. Costs a copy of the scene's CPU meshes
    /// (techniques read them) and uploads of the lights; the GPU geometry is shared.
    pub fn with_lights(&self, desc: &'static TechniqueDesc, lights: Vec<Light>, slots: u32) -> Result<FrameResources<'a>, Error> {
        let gpu = self.gpu;
        let max_layers = gpu.device.limits().max_texture_array_layers;
        if slots > max_layers {
            return Err(Error::Invalid(format!("{} S_l layers in flight, more than this device's {max_layers}", slots)));
        }
        let scene = Scene { lights, ..self.scene.clone() };
        let set = gpu.scoped(|| {
            let gpu_scene = self.gpu_scene.with_lights(gpu, &scene);
            let targets = self.targets.sharing_gbuffer(gpu, scene.lights.len(), slots);
            let frame_uniform = penumbra_gpu::uniform_buffer(&gpu.device, "light set frame uniform", &GpuFrame::to_gpu(self.view, &scene, self.settings));
            let bindings = FrameBindings::new(gpu, &gpu_scene, &targets, &frame_uniform, LightBinding::Storage);
            LightSet { scene, gpu_scene, targets, bindings }
        })?;
        let set: &'a LightSet = self.light_sets.push_get(Box::new(set));
        Ok(FrameResources { scene: &set.scene, gpu_scene: &set.gpu_scene, targets: &set.targets, bindings: &set.bindings, user: desc.user(), ..*self })
    }
}
