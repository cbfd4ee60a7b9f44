//! Error against the reference, on demand: the CPU tracer runs in a background thread at the
//! frame's own G-buffer points (as `reference points=gbuffer` does) while the viewer stays
//! live, then the view shows ΔS = S_l(technique) − S_l(reference) as the report's diverging heat
//! map (blue false-shadowed, red false-lit, grey background) and the misclassified fraction
//! (|ΔS| > 0.5, the report's). A job is for one frame: when the scene, camera, lights, size or
//! technique change, it is cancelled and a new one starts.

use penumbra::{FrameImages, Renderer};
use penumbra_scene::Scene;
use penumbra_scene::look::Look;
use penumbra_trace::{ReferenceScene, ReferenceSettings, ShadingPoint};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};

/// What a job's frame was: the same key, the same frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameKey {
    pub scene: String,
    pub look: Option<Look>,
    pub lights: u64,
    pub size: [u32; 2],
    /// The technique and its parameters, as `--technique T --set K=V...` would give them.
    pub technique: String,
}

/// |ΔS| above this is a misclassified pixel (penumbra-metrics' threshold).
const MISCLASSIFIED: f32 = 0.5;
/// Background pixels in the heat map: not measured.
const BACKGROUND: [u8; 3] = [160, 160, 160];

/// A finished comparison of one frame.
pub struct ErrorMap {
    /// RGBA8 heat map of light `light`'s ΔS, rows top to bottom.
    pub rgba: Vec<u8>,
    pub size: [u32; 2],
    /// Of surface pixels × lights.
    pub misclassified: f64,
    pub lights: usize,
}

pub struct Job {
    pub key: FrameKey,
    done: Arc<AtomicUsize>,
    total: usize,
    cancel: Arc<AtomicBool>,
    result: mpsc::Receiver<Result<Vec<Vec<f32>>, String>>,
    /// The technique's S_l and which pixels are surfaces, kept to compare with.
    technique: Vec<Vec<f32>>,
    surface: Vec<bool>,
    /// The reference's S_l once traced, or why it failed.
    reference: Option<Result<Vec<Vec<f32>>, String>>,
}

impl Job {
    /// Reads the frame `renderer` just rendered (`images`, with its G-buffer's shadow points)
    /// and starts tracing its points in a thread.
    pub fn start(key: FrameKey, scene: &Scene, renderer: &Renderer<'_>, images: FrameImages, seed: u64) -> anyhow::Result<Job> {
        let gbuffer = penumbra::frame::CpuGbuffer::read(renderer.gpu, &renderer.targets)?;
        let points: Vec<Option<ShadingPoint>> = (0..gbuffer.ws_position.len())
            .map(|i| {
                let (n, h) = (gbuffer.ws_normal[i], gbuffer.shadow_offset[i]);
                gbuffer.ws_position[i].map(|p| ShadingPoint { ws_position: p, ws_normal: n, ws_shadow_point: p + h * n })
            })
            .collect();
        let surface = points.iter().map(Option::is_some).collect();
        let (done, cancel) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicBool::new(false)));
        let (sender, result) = mpsc::channel();
        let total = points.len();
        let (scene, thread_done, thread_cancel) = (scene.clone(), done.clone(), cancel.clone());
        std::thread::Builder::new().name("reference".into()).spawn(move || {
            let traced = ReferenceScene::new(&scene).map_err(|e| e.to_string()).and_then(|tracer| {
                let settings = ReferenceSettings { seed, ..ReferenceSettings::default() };
                let progress = |p: penumbra_trace::Progress| thread_done.store(p.done, Ordering::Relaxed);
                penumbra_trace::gbuffer_lighting(&tracer, &points, &settings, &progress, &thread_cancel).map_err(|e| e.to_string())
            });
            // The viewer may have moved on and dropped the receiver: nothing to tell.
            let _ = sender.send(traced.map(|lit| lit.visibility));
        })?;
        Ok(Job { key, done, total, cancel, result, technique: images.visibility, surface, reference: None })
    }

    /// The fraction traced so far.
    pub fn progress(&self) -> f32 {
        self.done.load(Ordering::Relaxed) as f32 / self.total.max(1) as f32
    }

    /// Whether the reference has arrived (as of the last [`Job::poll`]).
    pub fn poll_done(&self) -> bool {
        self.reference.is_some()
    }

    /// Whether the thread is done (it may have failed: see [`Job::error_map`]).
    pub fn poll(&mut self) -> bool {
        if self.reference.is_none() {
            self.reference = match self.result.try_recv() {
                Ok(result) => Some(result),
                Err(mpsc::TryRecvError::Empty) => None,
                Err(mpsc::TryRecvError::Disconnected) => Some(Err("the reference thread stopped".into())),
            };
        }
        self.reference.is_some()
    }

    /// Light `light`'s error map once the reference is traced.
    pub fn error_map(&self, light: usize) -> Option<Result<ErrorMap, String>> {
        Some(match self.reference.as_ref()? {
            Ok(reference) => Ok(self.map(reference, light)),
            Err(e) => Err(e.clone()),
        })
    }

    fn map(&self, reference: &[Vec<f32>], light: usize) -> ErrorMap {
        let lights = reference.len().min(self.technique.len());
        let (mut wrong, mut measured) = (0usize, 0usize);
        for (technique, reference) in self.technique.iter().zip(reference).take(lights) {
            for (i, &on_surface) in self.surface.iter().enumerate() {
                if on_surface {
                    measured += 1;
                    wrong += ((technique[i] - reference[i]).abs() > MISCLASSIFIED) as usize;
                }
            }
        }
        let rgba = (0..self.surface.len())
            .flat_map(|i| {
                let [r, g, b] = match (self.surface[i], self.technique.get(light), reference.get(light)) {
                    (true, Some(t), Some(r)) => penumbra_metrics::diverging(t[i] - r[i]),
                    _ => BACKGROUND,
                };
                [r, g, b, 255]
            })
            .collect();
        ErrorMap { rgba, size: self.key.size, misclassified: wrong as f64 / measured.max(1) as f64, lights }
    }
}

impl Drop for Job {
    /// A job no one waits for stops tracing.
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}
