//! PNG files: the images a report shows. All 8-bit, rows top to bottom.

use crate::Error;
use crate::buffers::{check_len, tonemap_srgb8};
use crate::colormap::{diverging, magma};
use glam::Vec3;
use image::ExtendedColorType;
use std::path::Path;

/// Grey shown for background pixels in difference maps: they are not measured, and a neutral
/// grey keeps them apart from the white of "no error".
pub(crate) const UNMEASURED_GREY: [u8; 3] = [160, 160, 160];

/// Writes packed 8-bit RGB (`width × height × 3` bytes) as a PNG.
pub fn write_rgb8_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<(), Error> {
    let expected = width as usize * height as usize * 3;
    if rgb.len() != expected {
        return Err(Error::Size { what: "RGB bytes (3 per pixel)".into(), width, height, expected, got: rgb.len() });
    }
    save(path, rgb, width, height, ExtendedColorType::Rgb8)
}

/// S_l as a greyscale PNG: value S × 255 (clamped; white is lit, black is shadowed), not
/// gamma-encoded, so a grey level reads back as the visible fraction of the light.
pub fn write_visibility_png(path: &Path, visibility: &[f32], width: u32, height: u32) -> Result<(), Error> {
    check_len("S_l", visibility.len(), width, height)?;
    let grey: Vec<u8> =
        visibility.iter().map(|&s| if s.is_nan() { 0 } else { (s.clamp(0.0, 1.0) * 255.0).round() as u8 }).collect();
    save(path, &grey, width, height, ExtendedColorType::L8)
}

/// Linear radiance × exposure as an sRGB PNG, the mapping of [`tonemap_srgb8`].
pub fn write_radiance_png(path: &Path, radiance: &[Vec3], width: u32, height: u32, exposure: f32) -> Result<(), Error> {
    check_len("radiance", radiance.len(), width, height)?;
    save(path, &tonemap_srgb8(radiance, exposure), width, height, ExtendedColorType::Rgb8)
}

/// Signed S_l difference map, technique − reference, through [`diverging`]: blue is
/// false-shadowed, red is false-lit, white is exact; background pixels are grey.
pub fn write_difference_png(
    path: &Path,
    reference: &[f32],
    technique: &[f32],
    background: &[bool],
    width: u32,
    height: u32,
) -> Result<(), Error> {
    check_len("reference S_l", reference.len(), width, height)?;
    check_len("technique S_l", technique.len(), width, height)?;
    check_len("background mask", background.len(), width, height)?;
    let rgb: Vec<u8> = reference
        .iter()
        .zip(technique)
        .zip(background)
        .flat_map(|((&r, &t), &bg)| if bg { UNMEASURED_GREY } else { diverging(t - r) })
        .collect();
    save(path, &rgb, width, height, ExtendedColorType::Rgb8)
}

/// A FLIP error map (values in [0, 1]) as a PNG heat map through [`magma`].
pub fn write_flip_png(path: &Path, flip: &[f32], width: u32, height: u32) -> Result<(), Error> {
    check_len("FLIP map", flip.len(), width, height)?;
    let rgb: Vec<u8> = flip.iter().flat_map(|&e| magma(e)).collect();
    save(path, &rgb, width, height, ExtendedColorType::Rgb8)
}

fn save(path: &Path, bytes: &[u8], width: u32, height: u32, color: ExtendedColorType) -> Result<(), Error> {
    image::save_buffer_with_format(path, bytes, width, height, color, image::ImageFormat::Png)
        .map_err(|e| Error::Output { path: path.to_path_buf(), message: e.to_string() })
}
