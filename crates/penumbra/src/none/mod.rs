//! Technique `none`: no shadows. S_l = 1 everywhere; the frame's local term (facing.rs) makes
//! it 0 where the light cannot reach the surface's front, and shading needs nothing there.
//! It is the unshadowed baseline every other technique's frame time is compared with: one
//! clear per light.

use crate::Error;
use crate::technique::{FrameContext, MaterialHandling, Technique, TechniqueDesc};
use penumbra_gpu::wgpu;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "none",
    description: "No shadows: S_l = 1 wherever the surface faces the light (local illumination only)",
    params: &[],
    rules: &[],
    debug_aovs: &[],
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "cast nothing (no shadows at all)",
        translucent: "cast nothing (no shadows at all)",
    },
    check_scene: crate::technique::any_scene,
    applies: crate::technique::always_applies,
    baseline: true,
    quick: &[],
    shaders: Vec::new,
    construct: |_, _| Ok(Box::new(NoShadows)),
};

struct NoShadows;

impl Technique for NoShadows {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let label = format!("visibility/light{light_index}");
        let target = &ctx.frame.targets.visibility_layers[light_index];
        ctx.profiler.gpu_pass(ctx.frame.gpu, &label, |encoder, stamps| {
            penumbra_gpu::color_pass(encoder, "none: S_l = 1", target, wgpu::Color::WHITE, stamps);
        })?;
        Ok(())
    }
}
