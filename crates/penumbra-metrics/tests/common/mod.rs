//! A small fake comparison, written to a temporary directory: a reference and two techniques
//! on a 48×32 image with two lights (a hard shadow edge and a soft ramp).

// Each test binary compiles this module and uses a different part of it.
#![allow(dead_code)]

use glam::Vec3;
use penumbra_metrics::{
    Buffers, Comparer, Comparison, MetricsOptions, Param, PassTiming, ReferenceEntry, TechniqueEntry, TimingSource,
    Timings,
};

pub const W: u32 = 48;
pub const H: u32 = 32;
/// The top rows see no surface.
pub const BACKGROUND_ROWS: u32 = 4;
/// A technique name and parameter value that would break the page if not escaped.
pub const HOSTILE_NAME: &str = "pcf <b>bold</b> & \"quoted\"";
pub const HOSTILE_VALUE: &str = "\"><script>document.title='pwned'</script>";

pub struct Render {
    pub visibility: Vec<Vec<f32>>,
    pub radiance: Vec<Vec3>,
}

impl Render {
    pub fn buffers(&self) -> Buffers<'_> {
        Buffers { width: W, height: H, visibility: &self.visibility, radiance: &self.radiance }
    }
}

pub fn background() -> Vec<bool> {
    (0..W * H).map(|i| i / W < BACKGROUND_ROWS).collect()
}

/// Light 0 shadows x < `edge`; light 1 fades from 0 to 1 across the image.
pub fn render(edge: u32, ramp_offset: f32) -> Render {
    let hard: Vec<f32> = (0..W * H).map(|i| if i / W < BACKGROUND_ROWS || i % W >= edge { 1.0 } else { 0.0 }).collect();
    let soft: Vec<f32> = (0..W * H)
        .map(|i| {
            if i / W < BACKGROUND_ROWS { 1.0 } else { ((i % W) as f32 / (W - 1) as f32 + ramp_offset).clamp(0.0, 1.0) }
        })
        .collect();
    let radiance = (0..(W * H) as usize)
        .map(|i| {
            if i as u32 / W < BACKGROUND_ROWS {
                Vec3::ZERO
            } else {
                Vec3::new(0.8, 0.6, 0.4) * (0.6 * hard[i] + 0.3 * soft[i]) + Vec3::splat(0.02)
            }
        })
        .collect();
    Render { visibility: vec![hard, soft], radiance }
}

fn timing(label: &str, milliseconds: f64, source: TimingSource) -> PassTiming {
    PassTiming { label: label.into(), milliseconds, source }
}

/// What every fake technique says it makes of cut-outs and translucent casters (markup, to be
/// escaped).
pub const SHADOW_MAP_MATERIALS: &str = "cut-outs: alpha-tested; translucent: <i>a map</i>";

/// Writes every image of the fake comparison into `dir` and returns the comparison.
pub fn write_fake_comparison(dir: &std::path::Path) -> Comparison {
    let background = background();
    let reference = render(20, 0.0);
    let comparer = Comparer::new(reference.buffers(), &background, MetricsOptions::default()).expect("valid reference");
    let reference_entry = ReferenceEntry {
        name: "reference".into(),
        params: vec![Param::new("spp", "64")],
        materials: None,
        images: comparer.write_reference_images(dir, "reference").expect("reference images"),
        timings: Timings::new(vec![timing("reference/trace", 812.5, TimingSource::WallClock)]),
    };
    let fakes = [
        ("shadow-map", vec![Param::new("resolution", "1024")], render(21, 0.05), 1.9),
        (HOSTILE_NAME, vec![Param::new("taps", HOSTILE_VALUE)], render(17, -0.2), 3.4),
    ];
    let techniques = fakes
        .into_iter()
        .map(|(name, params, render, ms)| {
            let evaluation = comparer.evaluate(render.buffers()).expect("evaluation");
            let images = comparer.write_technique_images(dir, name, render.buffers(), &evaluation).expect("images");
            let timings = Timings::new(vec![
                timing("gbuffer", 0.42, TimingSource::GpuTimestamps),
                timing(&format!("{name}/visibility/light0"), ms, TimingSource::GpuTimestamps),
                timing(&format!("{name}/visibility/light1"), ms * 0.5, TimingSource::GpuTimestamps),
                timing("shade", 0.31, TimingSource::GpuTimestamps),
            ]);
            let materials = Some(SHADOW_MAP_MATERIALS.to_string());
            TechniqueEntry { name: name.into(), label: name.into(), params, materials, images, metrics: evaluation.metrics, timings, baseline: false }
        })
        .collect();
    Comparison {
        scene: "fake <scene> & co".into(),
        width: W,
        height: H,
        device: "Test GPU (Vulkan)".into(),
        options: *comparer.options(),
        reference: reference_entry,
        techniques,
        nothing_to_measure: None,
        ambient_occlusion: None,
    }
}
