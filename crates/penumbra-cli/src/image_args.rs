//! The image flags `render` and `compare` share.

use clap::Args;

#[derive(Args)]
pub struct ImageArgs {
    /// Image width in pixels (default 512; with only --height, from the camera's aspect).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (default from the width and the camera's aspect ratio).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel, for techniques that sample (the reference with points=traced);
    /// raster techniques shade one G-buffer sample per pixel.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: u32,
    /// Random seed for sampling techniques; the same seed gives the same image.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Exposure multiplier applied to linear radiance before the sRGB encoding (PNGs, and the
    /// image metrics of `compare`).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub exposure: f32,
}

impl ImageArgs {
    pub fn check(&self) -> anyhow::Result<()> {
        if !(self.exposure.is_finite() && self.exposure >= 0.0) {
            anyhow::bail!("--exposure must be a finite number ≥ 0, got {}", self.exposure);
        }
        Ok(())
    }
}
