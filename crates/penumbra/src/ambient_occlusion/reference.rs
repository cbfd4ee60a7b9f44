//! Method `reference`: the truth, penumbra_trace::ambient_occlusion at every G-buffer point on
//! the CPU (stratified cosine-weighted rays from the shadow point, through cut-outs and
//! translucent casters, the reference's BVH and ray offsets), deterministic for a seed.

use super::{AoDesc, AoMethod, RADIUS_RULE};
use crate::params::{ParamDesc, ParamKind, Params};
use crate::technique::{FrameContext, FrameInput, FrameResources, MaterialHandling};
use crate::{Error, cancel};
use penumbra_scene::Scene;
use penumbra_trace::ReferenceScene;
use penumbra_trace::ambient_occlusion::AoSettings;

/// `ao.samples` and `ao.radius` of the traced methods (reference, ray_traced).
pub(crate) const TRACED_PARAMS: &[ParamDesc] = &[
    ParamDesc {
        key: "samples",
        kind: ParamKind::Int { min: 1, max: 65536 },
        default: "256",
        doc: "cosine-weighted directions per pixel, stratified (a perfect square stratifies fully)",
    },
    ParamDesc {
        key: "radius",
        kind: ParamKind::Float { min: 0.0, max: f64::INFINITY },
        default: "inf",
        doc: "only occluders nearer than this count, in metres (obscurance, what screen-space methods estimate); inf: all of them, the physical truth",
    },
];

pub const DESC: AoDesc = AoDesc {
    name: "reference",
    description: "CPU ray-traced truth: stratified cosine-weighted rays from each G-buffer point (the reference tracer's BVH and offsets)",
    params: TRACED_PARAMS,
    rules: &[RADIUS_RULE],
    frame_inputs: &[FrameInput::CpuGbuffer],
    traces_rays: true,
    materials: MaterialHandling {
        cutouts: "alpha looked up at every hit: holes let the sky through (exact)",
        translucent: "each surface a ray crosses multiplies its visibility by 1 − alpha (exact)",
    },
    shaders: Vec::new,
    construct: Some(|params, setup, scene| Ok(Box::new(ReferenceAo::new(params, setup, scene)?))),
};

/// The tracer's settings from the parameters and the frame's seed.
pub(crate) fn settings(params: &Params, seed: u64) -> AoSettings {
    AoSettings { samples: params.int("samples") as u32, radius: params.float("radius") as f32, seed }
}

struct ReferenceAo<'a> {
    tracer: ReferenceScene<'a>,
    settings: AoSettings,
}

impl<'a> ReferenceAo<'a> {
    fn new(params: &Params, setup: &FrameResources<'_>, scene: &'a Scene) -> Result<ReferenceAo<'a>, Error> {
        Ok(ReferenceAo { tracer: ReferenceScene::new(scene)?, settings: settings(params, setup.settings.seed) })
    }
}

impl AoMethod for ReferenceAo<'_> {
    fn occlusion(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        let points = super::gbuffer_points(ctx.cpu_gbuffer()?);
        let (bar, progress) = crate::reference::progress_bar(points.len(), "ambient occlusion (reference)");
        let values = ctx.profiler.cpu_section(ctx.frame.gpu, "ambient_occlusion/reference", || {
            penumbra_trace::ambient_occlusion::gbuffer_ambient_occlusion(&self.tracer, &points, &self.settings, &progress, cancel::flag()).map_err(Error::from)
        })?;
        bar.finish_and_clear();
        ctx.write_ambient_occlusion(&values)
    }
}
