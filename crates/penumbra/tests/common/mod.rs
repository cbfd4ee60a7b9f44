//! What penumbra's image tests share: one way to render a frame, the named test scenes
//! ([`scenes`]), the pixel masks the checks count over and the misclassified fraction.
//!
//! Every test binary compiles this module and each uses a different part of it, so unused items
//! are expected here (they are used by another binary).
#![allow(dead_code)]

pub mod scenes;

use glam::Vec4;
use penumbra::planar_projection::receivers::{self, ReceiverSettings, Selection};
use penumbra::frame::Terminator;
use penumbra::{FrameImages, FrameSettings, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::Scene;

/// The size, seed and terminator of a test frame, seen from camera 0 with one sample per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub seed: u64,
    /// The CLI's default (`offset`) unless a test asks for `raw`.
    pub terminator: Terminator,
}

impl Frame {
    pub const fn square(size: u32, seed: u64) -> Frame {
        Frame { width: size, height: size, seed, terminator: Terminator::Offset }
    }

    /// The same frame with shadows decided at the triangles themselves.
    pub const fn raw(self) -> Frame {
        Frame { terminator: Terminator::Raw, ..self }
    }

    pub fn settings(self) -> FrameSettings {
        FrameSettings { width: self.width, height: self.height, camera: 0, spp: 1, seed: self.seed, terminator: self.terminator }
    }
}

pub fn renderer<'a>(gpu: &'a GpuContext, scene: &'a Scene, frame: Frame) -> Renderer<'a> {
    Renderer::new(gpu, scene, &frame.settings()).unwrap()
}

/// `KEY=VALUE` assignments as the registry parses them.
pub fn sets(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// One frame of `technique` with `--set` assignments `pairs`, on a renderer that may render
/// others (the G-buffer is drawn anew each frame).
pub fn render_on(renderer: &Renderer<'_>, technique: &str, pairs: &[(&str, &str)]) -> FrameImages {
    let mut technique = penumbra::build_technique(technique, &sets(pairs), renderer).unwrap();
    let frame = renderer.render(&mut technique).unwrap();
    renderer.read_images(frame).unwrap()
}

/// One frame of `technique` on a renderer of its own.
pub fn render(gpu: &GpuContext, scene: &Scene, frame: Frame, technique: &str, pairs: &[(&str, &str)]) -> FrameImages {
    render_on(&renderer(gpu, scene, frame), technique, pairs)
}

/// Every surface pixel (not the background).
pub fn foreground(images: &FrameImages) -> Vec<bool> {
    images.ws_position.iter().map(Option::is_some).collect()
}

/// Surface pixels that some light reaches: `none`'s radiance (unshadowed) above 0. A spot's
/// map covers its cone only, and outside it S_l multiplies zero irradiance.
pub fn lit(none: &FrameImages) -> Vec<bool> {
    none.ws_position.iter().zip(&none.radiance).map(|(p, l)| p.is_some() && l.max_element() > 0.0).collect()
}

/// What `planar_projection` finds by itself (`receivers=auto`): planes within 0.5° holding at
/// least 5 % of their mesh's area.
pub const RECEIVER_SETTINGS: ReceiverSettings = ReceiverSettings { angle_tolerance: 0.5f32.to_radians(), min_fraction: 0.05 };

/// Pixels whose G-buffer point lies on one of the scene's auto-found planar receivers.
pub fn planar_receivers(scene: &Scene, images: &FrameImages) -> Vec<bool> {
    let planes: Vec<Vec4> = receivers::find_receivers(scene, &Selection::Auto, &RECEIVER_SETTINGS).unwrap().iter().map(|r| r.ws_plane).collect();
    images
        .ws_position
        .iter()
        .zip(&images.ws_normal)
        .map(|(p, n)| p.is_some_and(|p| planes.iter().any(|plane| plane.dot(p.extend(1.0)).abs() < 1e-3 && plane.truncate().dot(*n) > 0.999)))
        .collect()
}

/// The fraction of `mask` pixels where |S − S_ref| > 0.5: a shadow where the reference has
/// light or the other way round. NaN on an empty mask, which no bound accepts.
pub fn misclassified(s: &[f32], s_ref: &[f32], mask: &[bool]) -> f64 {
    let (mut n, mut wrong) = (0usize, 0usize);
    for ((s, r), _) in s.iter().zip(s_ref).zip(mask).filter(|(_, m)| **m) {
        n += 1;
        wrong += ((s - r).abs() > 0.5) as usize;
    }
    wrong as f64 / n as f64
}

/// The fraction of `mask` pixels where two S_l differ by more than `tolerance` (an area light's
/// 1/N: one of N samples). NaN on an empty mask, which no bound accepts.
pub fn differing(s: &[f32], s_ref: &[f32], mask: &[bool], tolerance: f32) -> f64 {
    let total = mask.iter().filter(|m| **m).count();
    (0..s.len()).filter(|&i| mask[i] && (s[i] - s_ref[i]).abs() > tolerance).count() as f64 / total as f64
}

/// The root-mean-square S_l difference over `mask` pixels.
pub fn rmse(s: &[f32], s_ref: &[f32], mask: &[bool]) -> f64 {
    let (mut sum, mut total) = (0.0f64, 0usize);
    for i in (0..s.len()).filter(|&i| mask[i]) {
        sum += ((s[i] - s_ref[i]) as f64).powi(2);
        total += 1;
    }
    (sum / total as f64).sqrt()
}
