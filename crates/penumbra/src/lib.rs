//! penumbra: shadow techniques and the frame they plug into.
//!
//! Every technique fills the same buffer, the illumination function S_l per light and pixel,
//! so every technique can be compared with the CPU reference and with each other. See
//! docs/ARCHITECTURE.md for the frame and how to add a technique.

pub mod alpha_casters;
pub mod ambient_occlusion;
pub mod area_subdivision;
pub mod cpu_stages;
pub mod depth_pass;
pub mod frame;
pub mod gpu_scene;
pub mod layered_attenuation;
pub mod light_map;
pub mod multi_point;
pub mod none;
pub mod params;
pub mod penumbra_map;
pub mod planar_projection;
pub mod projective_texture;
pub mod radiosity;
pub mod ray_traced;
pub mod reference;
pub mod registry;
pub mod shadow_map;
pub mod shadow_volume;
pub mod technique;

pub use frame::{FrameImages, FrameSettings, Renderer};
pub use params::{ParamDesc, ParamError, ParamKind, Params};
pub use registry::REGISTRY;
pub use technique::{BuiltTechnique, MaterialHandling, Technique, TechniqueDesc};

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scene(#[from] penumbra_scene::SceneError),
    #[error(transparent)]
    Gpu(#[from] penumbra_gpu::GpuError),
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("unknown technique '{name}'; known techniques: {known}")]
    UnknownTechnique { name: String, known: String },
    #[error("the scene has no camera")]
    NoCamera,
    #[error("cannot write {path}: {message}")]
    Output { path: PathBuf, message: String },
    #[error("cannot read {path}: {message}")]
    Input { path: PathBuf, message: String },
    #[error(transparent)]
    Metrics(#[from] penumbra_metrics::Error),
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Trace(#[from] penumbra_trace::TraceError),
}

/// Ctrl-C: long CPU work (the reference tracer) polls this flag and stops cleanly.
pub mod cancel {
    use std::sync::atomic::{AtomicBool, Ordering};

    static REQUESTED: AtomicBool = AtomicBool::new(false);

    pub fn flag() -> &'static AtomicBool {
        &REQUESTED
    }

    pub fn request() {
        REQUESTED.store(true, Ordering::Relaxed);
    }

    /// Lowers the flag once the cancelled work has stopped, for a process that goes on (the
    /// Python module after a KeyboardInterrupt); the CLI ends instead.
    pub fn clear() {
        REQUESTED.store(false, Ordering::Relaxed);
    }
}

/// WGSL composition: screen-space passes share the frame bindings and the light code; camera
/// passes share the frame uniform and its one camera transform.
pub mod shaders {
    use crate::gpu_scene::LightCode;
    use penumbra_gpu::wgsl::{self, Value};

    pub const FRAME_UNIFORM: &str = include_str!("common/frame_uniform.wgsl");
    pub const FRAME: &str = include_str!("common/frame.wgsl");
    pub const LIGHTS: &str = include_str!("common/lights.wgsl");
    /// An area light's fixed points and their irradiance kernel (`point_kernel`), for passes
    /// that weigh point visibilities (multi_point, layered_attenuation).
    pub const EMITTER_POINTS: &str = include_str!("common/emitter_points.wgsl");
    /// A material's factors and the draw's texture (group 3), with the cut-out test, for
    /// passes that draw the scene's surfaces with their materials.
    pub const MATERIAL: &str = include_str!("common/material.wgsl");

    /// The Rust constants the shared WGSL reads: the `LIGHT_*` kinds, π, the sides of the
    /// polygon that stands in for a disk light, and `surface_on_plane`'s tolerance.
    pub fn shared_constants() -> String {
        let mut values: Vec<(&str, Value)> = LightCode::ALL.iter().map(|&c| (c.wgsl_name(), Value::U32(c as u32))).collect();
        values.push(("PI", Value::F32(std::f32::consts::PI)));
        values.push(("DISK_SEGMENTS", Value::U32(penumbra_scene::radiometry::DISK_SEGMENTS as u32)));
        values.push(("PLANE_TOLERANCE", Value::F32(crate::frame::PLANE_TOLERANCE)));
        wgsl::constants(&values)
    }

    /// `const PREFIX_WORD: u32 = code;` for every word of choice `T` (`FILTER_PCF`), the codes
    /// [`crate::params::code`] gives the variants: a pass's `override` constant set to a
    /// variant's code is compared with these, so the words and their numbers live only in Rust.
    pub fn choice_constants<T: crate::params::Choice>(prefix: &str) -> String {
        let names: Vec<String> = crate::params::words::<T>().iter().map(|w| format!("{prefix}_{}", w.to_uppercase())).collect();
        let values: Vec<(&str, Value)> = names.iter().enumerate().map(|(i, n)| (n.as_str(), Value::U32(i as u32))).collect();
        wgsl::constants(&values)
    }

    /// A screen-space pass: `vs_fullscreen`, the shared constants, the frame uniform, group 0,
    /// the light code, then the pass's own source.
    pub fn screen_space_source(own: &str) -> String {
        [penumbra_gpu::FULLSCREEN_WGSL, &shared_constants(), FRAME_UNIFORM, FRAME, LIGHTS, own].join("\n")
    }

    /// A pass that draws the scene from the camera and reads only the frame uniform.
    pub fn camera_source(own: &str) -> String {
        [FRAME_UNIFORM, own].join("\n")
    }

    /// Every shader module penumbra builds, composed, by name: the frame's and each registered
    /// technique's (validated by naga in a test).
    pub fn all() -> Vec<(&'static str, String)> {
        let mut all = crate::frame::shaders();
        all.extend(crate::ambient_occlusion::shaders());
        all.extend(crate::REGISTRY.iter().flat_map(|t| (t.shaders)()));
        all
    }

    #[cfg(test)]
    mod tests {
        #[test]
        fn every_wgsl_module_validates_with_naga() {
            for (name, source) in super::all() {
                let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&source)));
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
                    .validate(&module)
                    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&source)));
            }
        }
    }
}

/// Builds a technique by name with `KEY=VALUE` assignments, checked against its parameters:
/// [`registry::find`], [`TechniqueDesc::parse`] and [`TechniqueDesc::build`] in one call.
pub fn build_technique<'a>(name: &str, assignments: &[(String, String)], renderer: &'a Renderer<'_>) -> Result<BuiltTechnique<'a>, Error> {
    let desc = registry::find(name)?;
    desc.build(desc.parse(assignments)?, renderer)
}
