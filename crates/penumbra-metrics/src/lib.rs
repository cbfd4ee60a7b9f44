//! penumbra-metrics: how far a technique's output is from the CPU reference, and the report
//! that shows it.
//!
//! Plain data in, files out: no wgpu, no `penumbra`. A caller (the `penumbra compare` command)
//! hands over the reference's and each technique's buffers (S_l per light, linear radiance) as
//! [`Buffers`]; a [`Comparer`] built on the reference measures each technique
//! ([`Comparer::evaluate`]) and writes its PNGs; [`write_report`] writes `report.html` and
//! `report.json` beside them.
//!
//! What is measured (all over the foreground pixels; background pixels, a mask the caller
//! passes, are excluded):
//! - on S_l, per light and over all lights ([`VisibilityMetrics`]): mean absolute error, RMSE,
//!   the misclassified fraction (|ΔS| > 0.5) overall and near shadow boundaries
//!   ([`boundary_mask`]), and false-lit / false-shadowed counts;
//! - on the tone-mapped images ([`ImageMetrics`]): mean LDR-FLIP (Andersson et al. 2020, via
//!   NVIDIA's reference implementation in the `nv-flip` crate) and PSNR, on 8-bit sRGB and on
//!   linear radiance.
//!
//! ```no_run
//! use penumbra_metrics::{Buffers, Comparer, MetricsOptions};
//! # fn demo(s_ref: Vec<Vec<f32>>, l_ref: Vec<glam::Vec3>, s: Vec<Vec<f32>>, l: Vec<glam::Vec3>)
//! # -> Result<(), penumbra_metrics::Error> {
//! let background = vec![false; 64 * 64];
//! let reference = Buffers { width: 64, height: 64, visibility: &s_ref, radiance: &l_ref };
//! let comparer = Comparer::new(reference, &background, MetricsOptions::default())?;
//! let evaluation = comparer.evaluate(Buffers { width: 64, height: 64, visibility: &s, radiance: &l })?;
//! println!("misclassified: {:.2} %", 100.0 * evaluation.metrics.visibility.all_lights.misclassified_fraction);
//! # Ok(()) }
//! ```

mod ambient_occlusion;
mod buffers;
mod colormap;
mod compare;
mod image_metrics;
mod png;
mod report;
mod visibility;

pub use ambient_occlusion::{AoComparison, AoEntry, AoImages, AoMetrics, AoReference, ao_image_names, ao_metrics, ao_reference_image_name, write_ao_images, write_ao_reference_image};
pub use buffers::{Buffers, linear_to_srgb8, tonemap_srgb8};
pub use colormap::{diverging, magma};
pub use compare::{Comparer, Evaluation, Metrics, MetricsOptions};
pub use image_metrics::{ImageMetrics, flip_ldr, psnr_linear, psnr_srgb8};
pub use png::{write_difference_png, write_flip_png, write_radiance_png, write_rgb8_png, write_visibility_png};
pub use report::{
    BaselineFrame, Comparison, ErrorTimePoint, ErrorVsTime, Param, PassTiming, ReferenceEntry, ReferenceImages, ReportFiles, SCHEMA, TechniqueEntry,
    TechniqueImages, TimingSource, Timings, file_stem, report_html, report_json, write_report,
};
pub use visibility::{
    MISCLASSIFIED_DELTA, SOFT_SHADOW_MAX, SOFT_SHADOW_MIN, VisibilityMetrics, VisibilityReport, boundary_mask,
    visibility_metrics,
};

use std::path::PathBuf;

/// Everything that can go wrong: mismatched or non-finite input, bad options, unwritable files.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{what}: expected {expected} values for a {width}×{height} image, got {got}")]
    Size { what: String, width: u32, height: u32, expected: usize, got: usize },
    #[error("{what}: non-finite value {value} at pixel ({x}, {y})")]
    NonFinite { what: String, x: u32, y: u32, value: f32 },
    #[error("the images differ in size: reference {reference:?}, {what} {got:?}")]
    Dimensions { what: String, reference: (u32, u32), got: (u32, u32) },
    #[error("the reference has {reference} lights, {what} has {got}")]
    LightCount { what: String, reference: usize, got: usize },
    #[error("invalid option: {0}")]
    Option(String),
    #[error("invalid report: {0}")]
    Report(String),
    #[error("cannot write {path}: {message}")]
    Output { path: PathBuf, message: String },
}
