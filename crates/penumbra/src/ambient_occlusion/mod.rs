//! Ambient occlusion: the S of the ambient light (issue 28).
//!
//! `--ambient A` is a uniform sky of radiance A. A Lambertian point of albedo ρ reflects
//! ρ · A · AO(x) of it, where AO(x) = (1/π) ∫ V_r(x, ω) cos θ dω over the hemisphere of the
//! shading normal is the cosine-weighted fraction of the sky the point sees (within the radius
//! r when one is set: obscurance). The frame holds AO(x) in one R32Float target
//! ([`crate::frame::FrameTargets::ambient_occlusion`], 1 at the background), which the shade
//! pass multiplies into the ambient term, as it multiplies S_l into each light's.
//!
//! An ambient-occlusion *method* fills that target, once per frame after the G-buffer (and once
//! per translucent layer), before the shadow technique runs: the two are independent axes, so
//! any technique renders with any method. Methods live in [`AO_REGISTRY`], apart from the
//! shadow techniques; their parameters are `--set ao.KEY=VALUE`.
//!
//! - `none`: no pass, AO = 1 (the images of before, bit for bit).
//! - `reference`: the CPU tracer's estimator (penumbra_trace::ambient_occlusion), the truth the
//!   others are measured against.
//! - `ray_traced`: the same rays on the GPU (the reference's streams and BVH), optionally
//!   denoised.
//! - `ssao`, `hbao`, `gtao`: screen-space estimates from the G-buffer within a radius
//!   (screen_space/), at full or half resolution, filtered edge-aware.

mod ray_traced;
mod reference;
mod screen_space;

use crate::frame::CpuGbuffer;
use crate::params::{ParamDesc, ParamError, Params, Rule};
use crate::technique::{FrameContext, FrameInput, FrameResources, FrameUser, MaterialHandling};
use crate::Error;
use penumbra_gpu::wgpu;
use penumbra_scene::Scene;

/// One row of the ambient-occlusion table.
pub struct AoDesc {
    pub name: &'static str,
    /// One line: what it is and whom it is from.
    pub description: &'static str,
    /// Set as `--set ao.KEY=VALUE`.
    pub params: &'static [ParamDesc],
    pub rules: &'static [Rule],
    /// What it reads of the frame besides group 0.
    pub frame_inputs: &'static [FrameInput],
    /// Whether it traces rays (its `ao.samples` are ray counts, the truth's).
    pub traces_rays: bool,
    /// What its occluders make of cut-outs and translucent surfaces (`penumbra techniques --ao`;
    /// a method that cannot honour one warns when it is built for such a scene).
    pub materials: MaterialHandling,
    /// Every WGSL module it builds, composed, by name (validated with naga in a unit test).
    pub shaders: fn() -> Vec<(&'static str, String)>,
    /// Builds the method for a renderer's scene and size; `None` for `none`, which runs no pass.
    /// What it returns may borrow the scene but not the renderer (which keeps it).
    pub construct: Option<for<'a> fn(&Params, &FrameResources<'_>, &'a Scene) -> Result<Box<dyn AoMethod + 'a>, Error>>,
}

impl std::fmt::Debug for AoDesc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AoDesc").field("name", &self.name).finish_non_exhaustive()
    }
}

/// Every ambient-occlusion method, by name; `none` first (the default).
pub static AO_REGISTRY: &[AoDesc] = &[NONE, reference::DESC, ray_traced::DESC, screen_space::SSAO, screen_space::HBAO, screen_space::GTAO];

/// `none`: AO = 1, no pass.
const NONE: AoDesc = AoDesc {
    name: "none",
    description: "no ambient occlusion: AO = 1, the ambient term unshadowed (the default)",
    params: &[],
    rules: &[],
    frame_inputs: &[],
    traces_rays: false,
    materials: MaterialHandling { cutouts: "nothing occludes", translucent: "nothing occludes" },
    shaders: Vec::new,
    construct: None,
};

/// Finds a method by name; the error lists the known names.
pub fn find(name: &str) -> Result<&'static AoDesc, Error> {
    AO_REGISTRY.iter().find(|d| d.name == name).ok_or_else(|| {
        Error::Invalid(format!("unknown ambient occlusion method '{name}'; known methods: {}", AO_REGISTRY.iter().map(|d| d.name).collect::<Vec<_>>().join(", ")))
    })
}

/// The prefix of a method's keys in `--set`.
pub const KEY_PREFIX: &str = "ao.";

/// Splits `--set` assignments into the technique's and the ambient-occlusion method's (the
/// `ao.` ones, prefix removed), each in the order given.
pub fn split_sets(sets: &[(String, String)]) -> (Vec<(String, String)>, Vec<(String, String)>) {
    let (ao, technique): (Vec<_>, Vec<_>) = sets.iter().cloned().partition(|(k, _)| k.starts_with(KEY_PREFIX));
    let ao = ao.into_iter().map(|(k, v)| (k[KEY_PREFIX.len()..].to_string(), v)).collect();
    (technique, ao)
}

impl AoDesc {
    /// Checks `assignments` (keys without the `ao.` prefix) against the declared parameters and
    /// rules; errors name the keys as the user typed them (`ao.radius`).
    pub fn parse(&'static self, assignments: &[(String, String)]) -> Result<Params, Error> {
        Params::parse(self.name, self.params, self.rules, assignments).map_err(|e| {
            Error::Invalid(match e {
                ParamError::UnknownKey { key, .. } => {
                    let known: Vec<String> = self.params.iter().map(|p| format!("{KEY_PREFIX}{}", p.key)).collect();
                    let known = if known.is_empty() { format!("none ('{}' takes no parameters)", self.name) } else { known.join(", ") };
                    format!("ambient occlusion method '{}' has no parameter '{KEY_PREFIX}{key}'; known keys: {known}", self.name)
                }
                ParamError::BadValue { key, expected, value, .. } => {
                    format!("parameter '{KEY_PREFIX}{key}' of ambient occlusion method '{}' expects {expected}, got '{value}'", self.name)
                }
                ParamError::Repeated { key } => format!("parameter '{KEY_PREFIX}{key}' is set twice"),
                ParamError::Rule { assignments, reason, .. } => format!("ambient occlusion method '{}': {assignments}: {reason}", self.name),
                ParamError::Syntax(text) => format!("'{text}' is not KEY=VALUE"),
            })
        })
    }

    /// This method as the user of the frame's resources.
    pub(crate) fn user(&'static self) -> FrameUser {
        FrameUser { what: "ambient occlusion method", name: self.name, frame_inputs: self.frame_inputs }
    }
}

/// What an ambient-occlusion method does each frame.
pub trait AoMethod: Send {
    /// Writes AO(x) at every G-buffer point of the frame (or of the translucent layer the
    /// G-buffer holds) into `ctx.frame.targets.ambient_occlusion`: every pixel, 1 at the
    /// background. Its passes are timed by `ctx.profiler`.
    fn occlusion(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error>;

    /// Timed passes it records per frame beyond the [`AO_TIMED_PASSES`] the frame holds for it.
    fn extra_timed_passes(&self) -> u32 {
        0
    }
}

/// Timed passes the frame's profiler holds for a method each frame (and each translucent layer).
pub const AO_TIMED_PASSES: u32 = 8;

/// A method built for one renderer, with its row and parameters.
pub struct BuiltAo<'a> {
    pub desc: &'static AoDesc,
    pub params: Params,
    pub(crate) method: Option<Box<dyn AoMethod + 'a>>,
}

impl<'a> BuiltAo<'a> {
    /// `none`, which needs no renderer.
    pub fn none() -> BuiltAo<'a> {
        BuiltAo { desc: &AO_REGISTRY[0], params: AO_REGISTRY[0].parse(&[]).expect("none takes no parameters"), method: None }
    }

    /// Whether it runs a pass (all but `none`).
    pub fn is_active(&self) -> bool {
        self.method.is_some()
    }

    /// The traced truth of the quantity this method estimates: its radius (unbounded where it
    /// has none), its samples where it traces rays, else the reference's default.
    pub fn truth(&self, seed: u64) -> penumbra_trace::ambient_occlusion::AoSettings {
        let defaults = penumbra_trace::ambient_occlusion::AoSettings::default();
        penumbra_trace::ambient_occlusion::AoSettings {
            samples: if self.desc.traces_rays { self.params.int("samples") as u32 } else { defaults.samples },
            radius: if self.params.declares("radius") { self.params.float("radius") as f32 } else { defaults.radius },
            seed,
        }
    }
}

impl FrameContext<'_> {
    /// Uploads AO from the CPU (row-major, top row first, one f32 per pixel), and keeps it as
    /// the frame's CPU AO, so that neither the technique nor the readback reads it back.
    pub fn write_ambient_occlusion(&self, values: &[f32]) -> Result<(), Error> {
        let (w, h) = (self.frame.targets.width, self.frame.targets.height);
        if values.len() != (w * h) as usize {
            return Err(Error::Invalid(format!("AO upload of {} values for a {w}x{h} frame", values.len())));
        }
        self.frame.gpu.queue.write_texture(
            self.frame.targets.ambient_occlusion.as_image_copy(),
            bytemuck::cast_slice(values),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        if let Some(ao) = self.ambient_occlusion {
            let _ = ao.values.set(values.to_vec());
        }
        Ok(())
    }
}

/// The G-buffer's points as the tracer's shading points, shadows decided at each one's shadow
/// point (the terminator's offset); `None` at the background.
pub fn gbuffer_points(gbuffer: &CpuGbuffer) -> Vec<Option<penumbra_trace::ShadingPoint>> {
    (0..gbuffer.ws_position.len())
        .map(|i| {
            let (n, h) = (gbuffer.ws_normal[i], gbuffer.shadow_offset[i]);
            gbuffer.ws_position[i].map(|p| penumbra_trace::ShadingPoint { ws_position: p, ws_normal: n, ws_shadow_point: p + h * n })
        })
        .collect()
}

/// `ao.radius`'s rule: a distance > 0 (inf, the default of the traced methods, counts every
/// occluder).
pub(crate) const RADIUS_RULE: Rule = Rule {
    keys: &["radius"],
    doc: "radius > 0 (inf: every occluder counts)",
    check: |p| if p.float("radius") > 0.0 { Ok(()) } else { Err("the radius must be a distance > 0 (inf counts every occluder)".into()) },
};

/// The composed WGSL of every method, for validation.
pub fn shaders() -> Vec<(&'static str, String)> {
    AO_REGISTRY.iter().flat_map(|d| (d.shaders)()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_defaults_parse_and_errors_name_the_ao_keys() {
        for (i, d) in AO_REGISTRY.iter().enumerate() {
            assert!(AO_REGISTRY[..i].iter().all(|e| e.name != d.name), "{} is registered twice", d.name);
            d.parse(&[]).unwrap_or_else(|e| panic!("{}: {e}", d.name));
        }
        let reference = find("reference").unwrap();
        let set = |k: &str, v: &str| vec![(k.to_string(), v.to_string())];
        let e = reference.parse(&set("sample", "4")).unwrap_err().to_string();
        assert!(e.contains("'ao.sample'") && e.contains("ao.samples"), "{e}");
        for (k, v) in [("samples", "0"), ("radius", "nan"), ("radius", "0"), ("radius", "-1")] {
            let e = reference.parse(&set(k, v)).unwrap_err().to_string();
            assert!(e.contains("ao.") || e.contains("radius"), "{k}={v}: {e}");
        }
        assert_eq!(reference.parse(&set("radius", "inf")).unwrap().float("radius"), f64::INFINITY);
        assert!(find("hemisphere").unwrap_err().to_string().contains("known methods: none, reference"));
        let (technique, ao) = split_sets(&[("bias".into(), "0.1".into()), ("ao.samples".into(), "16".into())]);
        assert_eq!(technique, vec![("bias".to_string(), "0.1".to_string())]);
        assert_eq!(ao, vec![("samples".to_string(), "16".to_string())]);
    }
}
