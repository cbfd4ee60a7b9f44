//! Ambient occlusion measured against the reference's at the same radius (`compare --ao`): the
//! AO of the ambient sky, AO(x) ∈ [0, 1] per pixel, is compared as S_l is, over the surface
//! pixels (the background excluded): mean absolute error, RMSE and the signed mean (bias:
//! negative where a method occludes too much).

use crate::png::{write_difference_png, write_visibility_png};
use crate::report::{Param, Timings, file_stem};
use crate::Error;
use serde::Serialize;
use std::path::Path;

/// One method's AO error against the reference's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AoMetrics {
    /// Surface pixels measured.
    pub pixels: usize,
    pub mae: f64,
    pub rmse: f64,
    /// Mean of method − reference: below 0 it occludes too much, above too little.
    pub bias: f64,
}

/// The metrics of `ao` against `reference` over the pixels where `background` is false.
pub fn ao_metrics(reference: &[f32], ao: &[f32], background: &[bool]) -> Result<AoMetrics, Error> {
    if reference.len() != ao.len() || reference.len() != background.len() {
        return Err(Error::Report(format!("AO of {} pixels against a reference of {} ({} in the mask)", ao.len(), reference.len(), background.len())));
    }
    let (mut pixels, mut abs, mut squares, mut signed) = (0usize, 0.0f64, 0.0f64, 0.0f64);
    for ((&r, &a), &bg) in reference.iter().zip(ao).zip(background) {
        if bg {
            continue;
        }
        if !(r.is_finite() && a.is_finite()) {
            return Err(Error::Report(format!("non-finite AO {a} against {r}")));
        }
        let d = (a - r) as f64;
        pixels += 1;
        abs += d.abs();
        squares += d * d;
        signed += d;
    }
    let n = pixels.max(1) as f64;
    Ok(AoMetrics { pixels, mae: abs / n, rmse: (squares / n).sqrt(), bias: signed / n })
}

/// The reference's AO at one radius, which the methods of that radius are measured against.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AoReference {
    pub params: Vec<Param>,
    /// Occluders nearer than this count [m]; `null`: all of them.
    pub radius: Option<f64>,
    /// AO as a greyscale PNG (white: the whole sky).
    pub image: String,
    pub timings: Timings,
}

/// One method's run, measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AoEntry {
    /// The method's name in the ambient-occlusion table.
    pub name: String,
    /// What the report calls it: the name and the parameters that set it apart.
    pub label: String,
    pub params: Vec<Param>,
    pub radius: Option<f64>,
    /// The index of its truth in `references`.
    pub reference: usize,
    pub images: AoImages,
    pub metrics: AoMetrics,
    /// The whole frame (technique `none`) with this method.
    pub timings: Timings,
    /// The method's own passes: the timed passes labelled `ambient_occlusion/…`.
    pub ao_ms: f64,
}

/// File names of a method's images.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AoImages {
    pub ao: String,
    /// Signed AO difference, method − reference (blue: too occluded, red: too open).
    pub difference: String,
}

/// `ambient_occlusion` in report.json.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AoComparison {
    pub references: Vec<AoReference>,
    pub methods: Vec<AoEntry>,
    /// The frame without ambient occlusion (technique `none`), the methods' baseline.
    pub baseline_frame_ms: f64,
}

/// The file name of the truth at `radius` (`None`: unbounded).
pub fn ao_reference_image_name(index: usize) -> String {
    format!("ao-reference-{index}.png")
}

/// The file names of method entry `index` named `name`.
pub fn ao_image_names(index: usize, name: &str) -> AoImages {
    let stem = file_stem(&format!("ao-{index}-{name}"));
    AoImages { ao: format!("{stem}.png"), difference: format!("{stem}-difference.png") }
}

/// Writes the truth's image into `dir`; returns its name.
pub fn write_ao_reference_image(dir: &Path, index: usize, reference: &[f32], width: u32, height: u32) -> Result<String, Error> {
    let name = ao_reference_image_name(index);
    write_visibility_png(&dir.join(&name), reference, width, height)?;
    Ok(name)
}

/// Writes a method's AO and its difference map into `dir`.
#[allow(clippy::too_many_arguments)]
pub fn write_ao_images(dir: &Path, index: usize, name: &str, reference: &[f32], ao: &[f32], background: &[bool], width: u32, height: u32) -> Result<AoImages, Error> {
    let names = ao_image_names(index, name);
    write_visibility_png(&dir.join(&names.ao), ao, width, height)?;
    write_difference_png(&dir.join(&names.difference), reference, ao, background, width, height)?;
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_skip_the_background_and_sign_the_bias() {
        let reference = [1.0, 0.5, 0.2, 0.0];
        let ao = [0.0, 0.25, 0.4, 0.9];
        let m = ao_metrics(&reference, &ao, &[true, false, false, true]).unwrap();
        assert_eq!(m.pixels, 2);
        assert!((m.mae - 0.225).abs() < 1e-7 && (m.bias - (-0.025)).abs() < 1e-7);
        assert!((m.rmse - ((0.0625 + 0.04) / 2.0f64).sqrt()).abs() < 1e-7);
        assert!(ao_metrics(&reference, &ao[..3], &[false; 4]).is_err());
        assert!(ao_metrics(&[f32::NAN], &[1.0], &[false]).is_err());
    }
}
