//! The comparison report: `report.json` for tools, `report.html` for people.
//!
//! # `report.json`, schema `penumbra-compare/1`
//!
//! Key names are a contract: new keys may be added, existing ones keep their name and meaning
//! (a change bumps [`SCHEMA`]). Fractions are in [0, 1]; times in milliseconds; a `null` PSNR is
//! an infinite one (identical images).
//!
//! ```text
//! {
//!   "schema": "penumbra-compare/1",
//!   "scene": str, "width": int, "height": int, "device": str,
//!   "options": { "exposure": num, "boundary_radius": int, "pixels_per_degree": num },
//!   "reference": {
//!     "name": str, "params": [ { "key": str, "value": str } ], "materials": str|null,
//!     "images": { "image": file, "visibility": [file per light] },
//!     "timings": Timings
//!   },
//!   "techniques": [ {
//!     "name": str, "params": [ { "key": str, "value": str } ], "materials": str|null,
//!     "images": { "image": file, "visibility": [file per light],
//!                 "difference": [file per light], "flip": file },
//!     "metrics": {
//!       "visibility": { "per_light": [Visibility], "all_lights": Visibility },
//!       "image": { "pixels": int, "flip_mean": num, "psnr_srgb8_db": num|null,
//!                  "psnr_linear_db": num|null, "psnr_linear_peak": num }
//!     },
//!     "timings": Timings
//!   } ],
//!   "error_vs_time": {
//!     "points": [ { "entry": int, "label": str, "technique": str, "frame_ms": num,
//!                   "visibility_rmse": num, "flip_mean": num,
//!                   "pareto_rmse": bool, "pareto_flip": bool } ],
//!     "baselines": [ { "entry": int, "label": str, "technique": str, "frame_ms": num } ]
//!   },
//!   "ambient_occlusion": null | {
//!     "references": [ { "params": [Param], "radius": num|null, "image": file, "timings": Timings } ],
//!     "methods": [ { "name": str, "label": str, "params": [Param], "radius": num|null,
//!                    "reference": int, "images": { "ao": file, "difference": file },
//!                    "metrics": { "pixels": int, "mae": num, "rmse": num, "bias": num },
//!                    "timings": Timings, "ao_ms": num } ],
//!     "baseline_frame_ms": num
//!   },
//!   "ao_error_vs_time": null | { "points": [ { "entry": int, "label": str, "technique": str,
//!     "frame_ms": num, "visibility_rmse": num (the AO RMSE), "flip_mean": num (the AO MAE),
//!     "pareto_rmse": bool, "pareto_flip": bool } ], "baselines": [ ... ] }
//! }
//! Visibility = { "pixels": int, "mae": num, "rmse": num,
//!                "misclassified": int, "misclassified_fraction": num,
//!                "boundary_pixels": int, "boundary_misclassified": int,
//!                "boundary_misclassified_fraction": num,
//!                "false_lit": int, "false_shadowed": int }
//! Timings    = { "passes": [ { "label": str, "milliseconds": num,
//!                              "source": "gpu-timestamps" | "wall-clock" } ],
//!                "total_ms": num }
//! ```
//! `file` is a PNG file name in the report's directory. `ambient_occlusion` (`compare --ao`) holds
//! each ambient-occlusion method's AO against the reference's at its radius (`reference` indexes
//! `references`; a `null` radius is unbounded), over the surface pixels; its frame is technique
//! `none`'s with the method, `ao_ms` the method's own passes; `ao_error_vs_time` is its chart's
//! data in `error_vs_time`'s shape, the frame without AO as the baseline.
//!
//! `error_vs_time` repeats, for choosing a technique, what the entries already hold: one point
//! per non-baseline entry of `techniques` (`entry` is its index there) with its total frame time
//! (`timings.total_ms`), `all_lights` S_l RMSE and mean FLIP, and whether it is on the Pareto
//! front of (frame time, that error): no other point is at most as slow and at most as far off,
//! and strictly better in one (equal points are both on it). `baselines` lists the baselines'
//! frame times (`none`), which are not points. The front is computed even when
//! `nothing_to_measure` is set; the page then draws no chart.

mod chart;
mod error_time;
mod html;
mod label_place;
mod log_axis;
mod scatter;

pub use error_time::{BaselineFrame, ErrorTimePoint, ErrorVsTime};
pub use html::report_html;

use crate::{Error, Metrics, MetricsOptions};
use serde::Serialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The `schema` value of `report.json`.
pub const SCHEMA: &str = "penumbra-compare/1";

/// One `penumbra compare` run: the scene, the reference and the techniques measured against it.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub scene: String,
    pub width: u32,
    pub height: u32,
    /// The GPU (adapter name, backend) the techniques ran on.
    pub device: String,
    pub options: MetricsOptions,
    pub reference: ReferenceEntry,
    pub techniques: Vec<TechniqueEntry>,
    /// Why the comparison ranks nothing (no light reaches a visible surface, so every S_l is 0
    /// and every technique agrees with the reference), or `None` when there is something to
    /// measure.
    pub nothing_to_measure: Option<String>,
    /// The ambient-occlusion methods measured (`compare --ao`), `None` without.
    pub ambient_occlusion: Option<crate::AoComparison>,
}

/// The ground truth: how it was made and its images.
#[derive(Clone, Debug, Serialize)]
pub struct ReferenceEntry {
    pub name: String,
    pub params: Vec<Param>,
    /// How its shadows handle the scene's cut-outs and translucent casters
    /// (`cut-outs: …; translucent: …`); `None` (JSON `null`) for a scene without them.
    pub materials: Option<String>,
    pub images: ReferenceImages,
    pub timings: Timings,
}

/// One technique's run, measured.
#[derive(Clone, Debug, Serialize)]
pub struct TechniqueEntry {
    /// The technique's name in the technique table.
    pub name: String,
    /// What the report calls this entry: the name, and for a variant (`compare --variant`)
    /// the parameters that set it apart, e.g. `shadow_map warp=lispsm`.
    pub label: String,
    pub params: Vec<Param>,
    /// How its shadows handle the scene's cut-outs and translucent casters
    /// (`cut-outs: …; translucent: …`); `None` (JSON `null`) for a scene without them.
    pub materials: Option<String>,
    pub images: TechniqueImages,
    pub metrics: Metrics,
    pub timings: Timings,
    /// A baseline (`none`: no shadows at all) is shown and measured but never named best.
    pub baseline: bool,
}

/// A parameter that applies to the scene, `key=value`, and whether the user set it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Param {
    pub key: String,
    pub value: String,
    /// Set by the user; false for a default.
    pub set: bool,
}

impl Param {
    /// A parameter the user set.
    pub fn new(key: impl Into<String>, value: impl Into<String>) -> Param {
        Param { key: key.into(), value: value.into(), set: true }
    }

    /// A parameter left at its default.
    pub fn default_value(key: impl Into<String>, value: impl Into<String>) -> Param {
        Param { key: key.into(), value: value.into(), set: false }
    }
}

/// File names (in the report's directory) of a render's images.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceImages {
    /// Tone-mapped radiance.
    pub image: String,
    /// S_l per light, greyscale.
    pub visibility: Vec<String>,
}

/// File names of a technique's images and its error maps against the reference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TechniqueImages {
    pub image: String,
    pub visibility: Vec<String>,
    /// Signed S_l difference per light (blue false-shadowed, red false-lit).
    pub difference: Vec<String>,
    /// FLIP heat map of the tone-mapped images.
    pub flip: String,
}

/// Where a time came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimingSource {
    /// GPU timestamp queries around the pass.
    GpuTimestamps,
    /// Host wall clock (CPU work, or GPUs without timestamp queries; includes submission).
    WallClock,
}

/// One labelled pass's time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PassTiming {
    pub label: String,
    pub milliseconds: f64,
    pub source: TimingSource,
}

/// A render's passes and their sum.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Timings {
    passes: Vec<PassTiming>,
    total_ms: f64,
}

impl Timings {
    /// The total is the sum of the passes, so list every pass of the frame to be compared.
    pub fn new(passes: Vec<PassTiming>) -> Timings {
        let total_ms = passes.iter().map(|p| p.milliseconds).sum();
        Timings { passes, total_ms }
    }

    pub fn passes(&self) -> &[PassTiming] {
        &self.passes
    }

    pub fn total_ms(&self) -> f64 {
        self.total_ms
    }
}

/// The two report files written.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportFiles {
    pub html: PathBuf,
    pub json: PathBuf,
}

/// `name` as a file-name stem: ASCII letters, digits, `-` and `_` kept, anything else `_`.
pub fn file_stem(name: &str) -> String {
    let stem: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    if stem.is_empty() { "entry".to_string() } else { stem }
}

/// `report.json` as text (pretty-printed), schema in the module documentation.
pub fn report_json(comparison: &Comparison) -> Result<String, Error> {
    #[derive(Serialize)]
    struct Document<'a> {
        schema: &'static str,
        #[serde(flatten)]
        comparison: &'a Comparison,
        error_vs_time: ErrorVsTime,
        ao_error_vs_time: Option<ErrorVsTime>,
    }
    let error_vs_time = ErrorVsTime::new(&comparison.techniques);
    let ao_error_vs_time = comparison.ambient_occlusion.as_ref().map(ErrorVsTime::for_ambient_occlusion);
    serde_json::to_string_pretty(&Document { schema: SCHEMA, comparison, error_vs_time, ao_error_vs_time })
        .map_err(|e| Error::Report(format!("cannot serialize report.json: {e}")))
}

/// Writes `report.html` and `report.json` into `dir`, after checking that the comparison is
/// consistent and that every image it names is a plain file name already written in `dir`.
pub fn write_report(dir: &Path, comparison: &Comparison) -> Result<ReportFiles, Error> {
    check(dir, comparison)?;
    let files = ReportFiles { html: dir.join("report.html"), json: dir.join("report.json") };
    write(&files.json, &report_json(comparison)?)?;
    write(&files.html, &report_html(comparison))?;
    Ok(files)
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(|e| Error::Output { path: path.to_path_buf(), message: e.to_string() })
}

/// Checks light counts, finite times, and the image file names of every entry.
fn check(dir: &Path, comparison: &Comparison) -> Result<(), Error> {
    let lights = comparison.reference.images.visibility.len();
    let mut seen = HashSet::new();
    let mut files: Vec<&str> = comparison.reference.images.visibility.iter().map(String::as_str).collect();
    files.push(&comparison.reference.images.image);
    let mut timings = vec![(&comparison.reference.name, &comparison.reference.timings)];
    for t in &comparison.techniques {
        let images = &t.images;
        for (what, n) in [
            ("S_l images", images.visibility.len()),
            ("difference maps", images.difference.len()),
            ("per-light metrics", t.metrics.visibility.per_light.len()),
        ] {
            if n != lights {
                return Err(Error::Report(format!(
                    "technique '{}' has {n} {what}, the reference has {lights} lights",
                    t.name
                )));
            }
        }
        files.extend(images.visibility.iter().chain(&images.difference).map(String::as_str));
        files.extend([images.image.as_str(), images.flip.as_str()]);
        timings.push((&t.name, &t.timings));
    }
    if let Some(ao) = &comparison.ambient_occlusion {
        for m in &ao.methods {
            if m.reference >= ao.references.len() {
                return Err(Error::Report(format!("ambient occlusion '{}' names reference {} of {}", m.label, m.reference, ao.references.len())));
            }
            files.extend([m.images.ao.as_str(), m.images.difference.as_str()]);
            timings.push((&m.name, &m.timings));
        }
        // The truths are shared by the methods of their radius: each file once.
        files.extend(ao.references.iter().map(|r| r.image.as_str()));
        timings.extend(ao.references.iter().map(|r| (&comparison.reference.name, &r.timings)));
    }
    for (name, timing) in timings {
        if let Some(p) = timing.passes.iter().find(|p| !(p.milliseconds.is_finite() && p.milliseconds >= 0.0)) {
            return Err(Error::Report(format!("'{name}' pass '{}' has time {} ms", p.label, p.milliseconds)));
        }
    }
    for file in files {
        if file.is_empty() || file.contains(['/', '\\']) || file == ".." || file == "." {
            return Err(Error::Report(format!("image '{file}' is not a plain file name in the report directory")));
        }
        if !seen.insert(file) {
            return Err(Error::Report(format!("image '{file}' is used twice; give each entry its own stem")));
        }
        if !dir.join(file).is_file() {
            return Err(Error::Report(format!("image '{file}' is not in {}", dir.display())));
        }
    }
    Ok(())
}
