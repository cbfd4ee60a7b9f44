//! Technique `none`: no shadows. S_l = 1 wherever the light reaches the surface's front side
//! (N·L > 0, or part of an area light above the tangent plane), 0 elsewhere. It is the
//! unshadowed baseline every other technique's frame time is compared with.

use crate::Error;
use crate::frame::{VISIBILITY_FORMAT, draw_fullscreen, fullscreen_pipeline};
use crate::technique::{FrameContext, Technique, TechniqueDesc, TechniqueSetup};
use penumbra_gpu::wgpu;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "none",
    description: "No shadows: S_l = 1 wherever the surface faces the light (local illumination only)",
    params: &[],
    debug_aovs: &[],
    construct: |_, setup| Ok(Box::new(NoShadows::new(setup))),
};

pub fn source() -> String {
    crate::shaders::screen_space_source(include_str!("visibility.wgsl"))
}

struct NoShadows {
    pipeline: wgpu::RenderPipeline,
}

impl NoShadows {
    fn new(setup: &TechniqueSetup<'_>) -> NoShadows {
        let layouts = [Some(&setup.bindings.frame_layout), Some(&setup.bindings.light_layout)];
        NoShadows { pipeline: fullscreen_pipeline(setup.gpu, "none visibility", &source(), "fs_visibility", &layouts, VISIBILITY_FORMAT) }
    }
}

impl Technique for NoShadows {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let label = format!("visibility/light{light_index}");
        let target = &ctx.targets.visibility_layers[light_index];
        let groups = [&ctx.bindings.frame_group, &ctx.bindings.light_groups[light_index]];
        ctx.profiler.gpu_pass(ctx.gpu, &label, |encoder, stamps| {
            draw_fullscreen(encoder, "none visibility", target, &self.pipeline, &groups, stamps)
        })?;
        Ok(())
    }
}
