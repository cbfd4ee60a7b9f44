//! Technique `reference`: the CPU ground truth (penumbra-trace). Every other technique is
//! measured against it.
//!
//! - `points=gbuffer` (default): S_l at exactly the G-buffer points the GPU techniques shade,
//!   so a comparison is per pixel and exact; the radiance is the unbiased estimate
//!   emission + Σ_l ρ/π E_l + ρ·A·AO with E_l the traced, shadowed irradiance and AO the
//!   frame's ambient-occlusion method's (1 without one).
//! - `points=traced`: primary rays too (`--spp` samples over each pixel, box filter), so the
//!   reference can be compared with an independent renderer. With an ambient-occlusion method
//!   it traces the truth of the method's quantity at its own surfaces.
//!
//! Punctual lights give S_l ∈ {0,1} with one shadow ray; area lights take `light_samples`
//! stratified emitter samples per surface point (per pixel, or per camera sample when traced),
//! and S_l is the ratio of shadowed to unshadowed irradiance over those samples, so that the
//! frame's S_l · E_l shades exactly. The visible fraction of the emitter's area (unweighted) is
//! the debug AOV `visible_area`.
//!
//! `light_samples=0`, the default, picks the efficient count for the mode: 256 per pixel at
//! `points=gbuffer` (one point per pixel, which must be an accurate per-pixel truth) and at
//! `points=traced` with `--spp 1` (the pixel centre, the same estimate as the G-buffer's);
//! [`TRACED_LIGHT_SAMPLES`] per camera sample at `points=traced` with more samples, where the
//! pixel's spp · N emitter samples are stratified as one set, so that more camera samples
//! rather than more light samples per camera sample lower the error fastest (measured against
//! Mitsuba 3 at equal RMSE by `bench/peers/reference.sh`).

use crate::params::{ParamDesc, ParamKind, Params, Rule, words};
use crate::technique::{DebugAov, DebugImage, FrameContext, FrameInput, FrameResources, MaterialHandling, ReplacedOutputs, Surfaces, Technique, TechniqueDesc};
use crate::{Error, cancel};
use glam::Vec3;
use penumbra_scene::Scene;
use penumbra_trace::{PixelCamera, PointPattern, Progress, ReferenceScene, ReferenceSettings, ShadingPoint, TracedSettings};

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "reference",
    description: "CPU ray-traced ground truth: BVH, watertight shadow rays, stratified area-light sampling (S_l = shadowed over unshadowed irradiance)",
    params: &[
        ParamDesc {
            key: "points",
            kind: ParamKind::Choice(words::<Points>()),
            default: "gbuffer",
            doc: "gbuffer: trace from the raster G-buffer's surface points (per-pixel exact comparison); \
                  traced: primary rays too, --spp samples per pixel (box filter)",
        },
        ParamDesc {
            key: "light_samples",
            kind: ParamKind::Int { min: 0, max: 65536 },
            default: "0",
            doc: "stratified emitter samples per area light and surface point (a perfect square stratifies fully): per pixel at \
                  points=gbuffer, per camera sample at points=traced, where a pixel's --spp · N samples are stratified as one set; \
                  0: automatic, 256 at points=gbuffer or --spp 1, 4 per camera sample at points=traced with --spp > 1 (the most \
                  efficient at equal error)",
        },
        ParamDesc {
            key: "light_points",
            kind: ParamKind::Int { min: 0, max: crate::multi_point::MAX_SAMPLES as i64 },
            default: "0",
            doc: "0: light_samples random samples per pixel; N: the same N fixed points on every area light for every pixel, \
                  those `multi_point samples=N` casts from (same seed and light_pattern), for a per-pixel comparison",
        },
        ParamDesc {
            key: "light_pattern",
            kind: ParamKind::Choice(words::<PointPattern>()),
            default: "stratified",
            doc: "light_points > 0: how the fixed points are placed (multi_point's `pattern`)",
        },
        ParamDesc {
            key: "bounces",
            kind: ParamKind::Int { min: 0, max: 32 },
            default: "0",
            doc: "indirect light: Lambertian bounces after the first, with next-event estimation at each (0: direct light only); changes the radiance, not S_l",
        },
        ParamDesc {
            key: "bounce_samples",
            kind: ParamKind::Int { min: 1, max: 4096 },
            default: "16",
            doc: "bounces > 0: cosine-weighted paths per pixel",
        },
    ],
    rules: &[Rule {
        keys: &["points", "bounces"],
        doc: "bounces > 0 traces from the G-buffer's points (points=gbuffer)",
        check: |p| {
            if p.int("bounces") > 0 && p.choice::<Points>("points") == Points::Traced {
                Err("indirect bounces are traced from the G-buffer's points: use points=gbuffer".into())
            } else {
                Ok(())
            }
        },
    }],
    debug_aovs: &[DebugAov {
        name: "visible_area",
        doc: "the fraction of each light's area above the tangent plane that reaches the point, unweighted: the mean \
              transmittance of its samples (S_l is irradiance-weighted; the two agree for punctual lights); one channel per light",
    }],
    frame_inputs: &[FrameInput::CpuGbuffer],
    materials: MaterialHandling {
        cutouts: "alpha looked up at every hit with the file's sampler: holes let the ray through (exact)",
        translucent: "each surface a shadow ray crosses multiplies S_l by 1 − alpha (exact)",
    },
    check_scene: crate::technique::any_scene,
    applies,
    baseline: false,
    quick: &["light_samples=4"],
    shaders: Vec::new,
    construct: |params, setup| Ok(Box::new(Reference::new(params, setup)?)),
};

/// The light sampling matters only where there is an area light to sample; `light_samples`
/// only without fixed points, `light_pattern` only with them.
fn applies(key: &str, params: &Params, scene: &Scene) -> bool {
    let area = scene.lights.iter().any(|l| !l.is_punctual());
    let fixed = params.int("light_points") > 0;
    match key {
        "light_samples" => area && !fixed,
        "light_points" => area,
        "light_pattern" => area && fixed,
        "bounce_samples" => params.int("bounces") > 0,
        _ => true,
    }
}

/// Where the reference traces from (`points`).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Points {
    /// The raster G-buffer's surface points: a per-pixel exact comparison.
    Gbuffer,
    /// Its own primary rays, `--spp` per pixel.
    Traced,
}

struct Reference<'a> {
    tracer: ReferenceScene<'a>,
    points: Points,
    settings: ReferenceSettings,
    spp: u32,
    /// Where traced primary hits start their shadow rays (G-buffer points carry it already).
    terminator: penumbra_scene::terminator::Terminator,
    camera: PixelCamera,
    /// This frame's S_l per light and outputs, from `begin_frame`.
    frame: Option<(Vec<Vec<f32>>, ReplacedOutputs)>,
    /// This frame's visible area fraction per light (the `visible_area` AOV).
    visible_area: Vec<Vec<f32>>,
    indirect: penumbra_trace::indirect::IndirectSettings,
}

impl<'a> Reference<'a> {
    fn new(params: &Params, setup: &FrameResources<'a>) -> Result<Reference<'a>, Error> {
        let s = setup.settings;
        Ok(Reference {
            tracer: match params.int("light_points") {
                0 => ReferenceScene::new(setup.scene)?,
                n => ReferenceScene::new(setup.scene)?.with_fixed_points(n as u32, params.choice("light_pattern"), s.seed),
            },
            points: params.choice("points"),
            settings: ReferenceSettings { light_samples: light_samples(params.int("light_samples"), params.choice("points"), s.spp), seed: s.seed },
            spp: s.spp,
            terminator: s.terminator,
            camera: PixelCamera::from_camera(&setup.scene.cameras[s.camera], s.width, s.height),
            frame: None,
            visible_area: Vec::new(),
            indirect: penumbra_trace::indirect::IndirectSettings::new(params.int("bounces") as u32, params.int("bounce_samples") as u32),
        })
    }
}

/// Emitter samples per camera sample that `light_samples=0` gives `points=traced` with more
/// than one camera sample: on `area-light` at 256², 4 reached a given radiance RMSE sooner
/// than 1 or 16 at every --spp measured (bench/peers/reference.sh).
pub const TRACED_LIGHT_SAMPLES: u32 = 4;

/// `light_samples` resolved: an explicit count as given, 0 the mode's efficient default.
fn light_samples(param: i64, points: Points, spp: u32) -> u32 {
    match (param, points) {
        (0, Points::Traced) if spp > 1 => TRACED_LIGHT_SAMPLES,
        (0, _) => ReferenceSettings::default().light_samples,
        (n, _) => n as u32,
    }
}

/// A progress bar on stderr (drawn only on a terminal) fed from rayon's threads.
pub(crate) fn progress_bar(total: usize, what: &str) -> (indicatif::ProgressBar, impl Fn(Progress) + Sync) {
    let bar = indicatif::ProgressBar::new(total as u64)
        .with_style(indicatif::ProgressStyle::with_template("{msg} {bar:40} {percent:>3}% {eta}").expect("valid template"))
        .with_message(what.to_string());
    let feed = bar.clone();
    (bar, move |p: Progress| feed.set_position(p.done as u64))
}

use crate::ambient_occlusion::gbuffer_points;

impl Reference<'_> {
    /// Every light at `points`, with a progress bar, timed as `reference/trace`.
    fn trace_points(&self, ctx: &mut FrameContext<'_>, points: &[Option<ShadingPoint>]) -> Result<penumbra_trace::LightBuffers, Error> {
        let (bar, progress) = progress_bar(points.len(), "reference (G-buffer points)");
        let lit = ctx.profiler.cpu_section(ctx.frame.gpu, "reference/trace", || {
            penumbra_trace::gbuffer_lighting(&self.tracer, points, &self.settings, &progress, cancel::flag()).map_err(Error::from)
        })?;
        bar.finish_and_clear();
        Ok(lit)
    }
}

/// emission + Σ_l ρ/π E_l + ρ·A·AO at one G-buffer pixel.
fn gbuffer_radiance(scene: &Scene, albedo: Vec3, emission: Vec3, ao: f32, irradiance: impl Iterator<Item = Vec3>) -> Vec3 {
    let reflected: Vec3 = irradiance.sum();
    // A · 1 is A exactly: without an AO method the radiance keeps its bits.
    emission + albedo * (reflected / std::f32::consts::PI + scene.ambient * ao)
}

impl Technique for Reference<'_> {
    fn begin_frame(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        let (gpu, scene) = (ctx.frame.gpu, ctx.frame.scene);
        let frame = match self.points {
            Points::Gbuffer => {
                let gbuffer = ctx.cpu_gbuffer()?.clone();
                let points = gbuffer_points(&gbuffer);
                let lit = self.trace_points(ctx, &points)?;
                let ao = ctx.ambient_occlusion()?;
                let mut radiance: Vec<Vec3> = (0..points.len())
                    .map(|i| match points[i] {
                        None => Vec3::ZERO,
                        Some(_) => {
                            let ao = ao.map_or(1.0, |ao| ao[i]);
                            gbuffer_radiance(scene, gbuffer.albedo[i], gbuffer.emission[i], ao, lit.irradiance.iter().map(|e| e[i]))
                        }
                    })
                    .collect();
                // With ambient occlusion the sky is lit at the bounces' points too.
                self.indirect.sky = ctx.ambient_occlusion_truth();
                if self.indirect.bounces > 0 {
                    let (bar, progress) = progress_bar(points.len(), "reference (indirect)");
                    let indirect = ctx.profiler.cpu_section(gpu, "reference/indirect", || {
                        penumbra_trace::indirect::gbuffer_indirect(&self.tracer, &points, &gbuffer.albedo, &self.indirect, &self.settings, self.terminator, &progress, cancel::flag())
                            .map_err(Error::from)
                    })?;
                    bar.finish_and_clear();
                    radiance.iter_mut().zip(indirect).for_each(|(l, i)| *l += i);
                }
                self.visible_area = lit.visible_area;
                (lit.visibility, ReplacedOutputs { radiance, surfaces: None })
            }
            Points::Traced => {
                let settings = TracedSettings { spp: self.spp, reference: self.settings, terminator: self.terminator, ambient_occlusion: ctx.ambient_occlusion_truth() };
                let total = (self.camera.width * self.camera.height) as usize;
                let (bar, progress) = progress_bar(total, "reference (traced)");
                let image = ctx.profiler.cpu_section(gpu, "reference/trace", || {
                    penumbra_trace::render_traced(&self.tracer, &self.camera, &settings, &progress, cancel::flag())
                        .map_err(Error::from)
                })?;
                bar.finish_and_clear();
                let surfaces = Surfaces {
                    ws_position: image.ws_position.iter().zip(&image.depth).map(|(p, d)| d.is_finite().then_some(*p)).collect(),
                    ws_normal: image.ws_normal,
                    depth: image.depth,
                    ambient_occlusion: settings.ambient_occlusion.is_some().then_some(image.ambient_occlusion),
                };
                self.visible_area = image.visible_area;
                (image.visibility, ReplacedOutputs { radiance: image.radiance, surfaces: Some(surfaces) })
            }
        };
        self.frame = Some(frame);
        Ok(())
    }

    /// A translucent layer: S_l at its points, which the frame's shade pass lights (direct
    /// light only, also with `bounces`); the opaque frame's radiance and `visible_area` stay.
    fn begin_translucent_layer(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        let points = gbuffer_points(ctx.cpu_gbuffer()?);
        let lit = self.trace_points(ctx, &points)?;
        self.frame = Some((lit.visibility, ReplacedOutputs { radiance: Vec::new(), surfaces: None }));
        Ok(())
    }

    fn traces_own_surfaces(&self) -> bool {
        self.points == Points::Traced
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let (visibility, _) = self.frame.as_ref().ok_or_else(|| Error::Invalid("reference: no frame traced".into()))?;
        ctx.write_visibility(light_index, &visibility[light_index])
    }

    fn replaced_outputs(&mut self) -> Option<ReplacedOutputs> {
        self.frame.take().map(|(_, outputs)| outputs)
    }

    fn render_debug_aovs(&mut self, _ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        if !names.contains(&"visible_area") {
            return Ok(Vec::new());
        }
        if self.visible_area.is_empty() && !self.tracer.scene.lights.is_empty() {
            return Err(Error::Invalid("reference: visible_area asked for before a frame was traced".into()));
        }
        let channels = self.visible_area.iter().enumerate().map(|(l, a)| (format!("light{l}"), a.clone())).collect();
        Ok(vec![DebugImage { name: "visible_area", channels, size: None }])
    }
}

#[cfg(test)]
mod tests {
    use super::{Points, TRACED_LIGHT_SAMPLES, light_samples};

    #[test]
    fn the_parameter_defaults_are_the_tracer_defaults() {
        let params = super::DESC.parse(&[]).unwrap();
        let defaults = penumbra_trace::ReferenceSettings::default();
        assert_eq!(params.int("light_samples"), 0);
        assert_eq!(light_samples(0, params.choice("points"), 64), defaults.light_samples);
    }

    #[test]
    fn automatic_light_samples_follow_the_mode_and_explicit_counts_stay() {
        assert_eq!(light_samples(0, Points::Gbuffer, 64), 256);
        assert_eq!(light_samples(0, Points::Traced, 1), 256);
        assert_eq!(light_samples(0, Points::Traced, 16), TRACED_LIGHT_SAMPLES);
        assert_eq!(light_samples(256, Points::Traced, 16), 256);
        assert_eq!(light_samples(9, Points::Gbuffer, 1), 9);
    }
}
