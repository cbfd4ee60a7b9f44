//! A reference, measured once, against which techniques are evaluated and drawn.

use crate::buffers::{Buffers, check_len, tonemap_srgb8};
use crate::image_metrics::{ImageMetrics, flip_ldr, foreground_mean, psnr_linear, psnr_srgb8};
use crate::png::{write_difference_png, write_flip_png, write_radiance_png, write_visibility_png};
use crate::report::{ReferenceImages, TechniqueImages, file_stem};
use crate::visibility::{VisibilityReport, boundary_mask, visibility_metrics};
use crate::{Error, VisibilityMetrics};
use serde::Serialize;
use std::path::Path;

/// How a comparison measures; written into `report.json` as `options`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MetricsOptions {
    /// Radiance scale before sRGB encoding, for the PNGs, FLIP and the sRGB PSNR.
    pub exposure: f32,
    /// Half-width (px) of the square around a reference shadow boundary ([`boundary_mask`]).
    pub boundary_radius: u32,
    /// FLIP's viewing condition; 67 (FLIP's default) is 0.7 m from a 0.7 m wide 4K display.
    pub pixels_per_degree: f32,
}

impl Default for MetricsOptions {
    fn default() -> Self {
        MetricsOptions { exposure: 1.0, boundary_radius: 2, pixels_per_degree: nv_flip::DEFAULT_PIXELS_PER_DEGREE }
    }
}

/// Everything measured for one technique: `metrics` in `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    pub visibility: VisibilityReport,
    pub image: ImageMetrics,
}

/// One technique's metrics and its FLIP map (per pixel in [0, 1]), for [`Comparer::write_technique_images`].
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub metrics: Metrics,
    pub flip_map: Vec<f32>,
}

/// The reference render with what every evaluation reuses: the boundary masks and the
/// tone-mapped image.
#[derive(Debug)]
pub struct Comparer<'a> {
    reference: Buffers<'a>,
    background: &'a [bool],
    boundaries: Vec<Vec<bool>>,
    reference_srgb8: Vec<u8>,
    options: MetricsOptions,
}

impl<'a> Comparer<'a> {
    /// Checks the reference and the options and measures the reference's boundaries.
    ///
    /// `background[i]` is true where pixel i sees no surface; those pixels are excluded from
    /// every metric.
    pub fn new(reference: Buffers<'a>, background: &'a [bool], options: MetricsOptions) -> Result<Self, Error> {
        if !(options.exposure.is_finite() && options.exposure > 0.0) {
            return Err(Error::Option(format!("exposure must be positive, got {}", options.exposure)));
        }
        if !(options.pixels_per_degree.is_finite() && options.pixels_per_degree > 0.0) {
            return Err(Error::Option(format!(
                "pixels per degree must be positive, got {}",
                options.pixels_per_degree
            )));
        }
        reference.validate("reference")?;
        check_len("background mask", background.len(), reference.width, reference.height)?;
        let boundaries = reference
            .visibility
            .iter()
            .map(|s| boundary_mask(s, background, reference.width, reference.height, options.boundary_radius))
            .collect::<Result<_, _>>()?;
        let reference_srgb8 = tonemap_srgb8(reference.radiance, options.exposure);
        Ok(Comparer { reference, background, boundaries, reference_srgb8, options })
    }

    pub fn options(&self) -> &MetricsOptions {
        &self.options
    }

    /// Measures a technique against the reference. Cost: one FLIP evaluation plus O(pixels × lights).
    pub fn evaluate(&self, technique: Buffers<'_>) -> Result<Evaluation, Error> {
        self.check_matches(&technique)?;
        let (w, h) = (self.reference.width, self.reference.height);
        let per_light = self
            .reference
            .visibility
            .iter()
            .zip(technique.visibility)
            .zip(&self.boundaries)
            .map(|((r, t), b)| visibility_metrics(r, t, self.background, b, w, h))
            .collect::<Result<Vec<VisibilityMetrics>, _>>()?;
        let technique_srgb8 = tonemap_srgb8(technique.radiance, self.options.exposure);
        let flip_map = flip_ldr(&self.reference_srgb8, &technique_srgb8, w, h, self.options.pixels_per_degree)?;
        let peak = 1.0 / f64::from(self.options.exposure);
        let image = ImageMetrics {
            pixels: self.background.iter().filter(|bg| !**bg).count() as u64,
            flip_mean: foreground_mean(&flip_map, self.background),
            psnr_srgb8_db: psnr_srgb8(&self.reference_srgb8, &technique_srgb8, self.background),
            psnr_linear_db: psnr_linear(self.reference.radiance, technique.radiance, self.background, peak),
            psnr_linear_peak: peak,
        };
        Ok(Evaluation { metrics: Metrics { visibility: VisibilityReport::new(per_light), image }, flip_map })
    }

    /// The names [`Comparer::write_reference_images`] gives its files, without writing them (a
    /// report kept in memory, Python's `penumbra.compare` without `out`).
    pub fn reference_image_names(&self, stem: &str) -> ReferenceImages {
        render_image_names(&file_stem(stem), self.reference.visibility.len())
    }

    /// The names [`Comparer::write_technique_images`] gives its files, without writing them.
    pub fn technique_image_names(&self, stem: &str) -> TechniqueImages {
        let stem = file_stem(stem);
        let rendered = render_image_names(&stem, self.reference.visibility.len());
        let difference = (0..self.reference.visibility.len()).map(|l| format!("{stem}-difference-light{l}.png")).collect();
        TechniqueImages { image: rendered.image, visibility: rendered.visibility, difference, flip: format!("{stem}-flip.png") }
    }

    /// Writes the reference's image and S_l PNGs into `dir` as `<stem>-image.png` and
    /// `<stem>-visibility-light<l>.png` (`stem` made file-safe by [`file_stem`]).
    pub fn write_reference_images(&self, dir: &Path, stem: &str) -> Result<ReferenceImages, Error> {
        write_render_images(dir, &file_stem(stem), &self.reference, self.options.exposure)
    }

    /// Writes a technique's image, S_l, S_l difference (`<stem>-difference-light<l>.png`) and
    /// FLIP (`<stem>-flip.png`) PNGs into `dir`; `evaluation` is `evaluate(technique)`'s.
    pub fn write_technique_images(
        &self,
        dir: &Path,
        stem: &str,
        technique: Buffers<'_>,
        evaluation: &Evaluation,
    ) -> Result<TechniqueImages, Error> {
        self.check_matches(&technique)?;
        let (w, h) = (self.reference.width, self.reference.height);
        let names = self.technique_image_names(stem);
        write_render_images(dir, &file_stem(stem), &technique, self.options.exposure)?;
        for ((r, t), name) in self.reference.visibility.iter().zip(technique.visibility).zip(&names.difference) {
            write_difference_png(&dir.join(name), r, t, self.background, w, h)?;
        }
        write_flip_png(&dir.join(&names.flip), &evaluation.flip_map, w, h)?;
        Ok(names)
    }

    fn check_matches(&self, technique: &Buffers<'_>) -> Result<(), Error> {
        let reference = (self.reference.width, self.reference.height);
        if (technique.width, technique.height) != reference {
            let got = (technique.width, technique.height);
            return Err(Error::Dimensions { what: "technique".into(), reference, got });
        }
        if technique.visibility.len() != self.reference.visibility.len() {
            let (reference, got) = (self.reference.visibility.len(), technique.visibility.len());
            return Err(Error::LightCount { what: "the technique".into(), reference, got });
        }
        technique.validate("technique")
    }
}

/// `<stem>-image.png` and `<stem>-visibility-light<l>.png` for `lights` lights.
fn render_image_names(stem: &str, lights: usize) -> ReferenceImages {
    ReferenceImages { image: format!("{stem}-image.png"), visibility: (0..lights).map(|l| format!("{stem}-visibility-light{l}.png")).collect() }
}

fn write_render_images(dir: &Path, stem: &str, buffers: &Buffers<'_>, exposure: f32) -> Result<ReferenceImages, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Output { path: dir.to_path_buf(), message: e.to_string() })?;
    let (w, h) = (buffers.width, buffers.height);
    let names = render_image_names(stem, buffers.visibility.len());
    write_radiance_png(&dir.join(&names.image), buffers.radiance, w, h, exposure)?;
    for (s, name) in buffers.visibility.iter().zip(&names.visibility) {
        write_visibility_png(&dir.join(name), s, w, h)?;
    }
    Ok(names)
}
