//! The per-pass GPU times of the last frames as a live bar chart, with the frame time.

use penumbra_gpu::PassTime;

/// How much of each new frame's time goes into the shown average (an exponential moving
/// average, so the bars move smoothly yet follow a change within a few frames).
const SMOOTHING: f64 = 0.2;

/// How often the chart's numbers change, at most: every [`REFRESH`] and [`REFRESH_FRAMES`]
/// frames, whichever is later. A panel that changes is drawn again by egui, a pass that costs
/// 10–25 ms on llvmpipe, so at 4 frames a second a 250 ms refresh alone redrew it every frame.
const REFRESH: std::time::Duration = std::time::Duration::from_millis(500);
const REFRESH_FRAMES: u32 = 4;

#[derive(Default)]
pub struct TimingChart {
    /// (label, smoothed milliseconds), in the frame's pass order.
    passes: Vec<(String, f64)>,
    /// The viewer's whole frame (render, UI and present), smoothed.
    pub viewer_frame_ms: f64,
    /// What the chart shows, refreshed every [`REFRESH`]: passes, frame and viewer frame.
    shown: (Vec<(String, f64)>, f64, f64),
    shown_at: Option<std::time::Instant>,
    /// Frames recorded since the shown numbers were taken.
    frames_since: u32,
}

impl TimingChart {
    /// Takes a new frame's pass times; a pass list that changed (another technique, lights)
    /// starts over.
    pub fn record(&mut self, timings: &[PassTime]) {
        let same = self.passes.len() == timings.len() && self.passes.iter().zip(timings).all(|((label, _), t)| *label == t.label);
        if !same {
            self.passes = timings.iter().map(|t| (t.label.clone(), t.milliseconds)).collect();
            return;
        }
        self.frames_since += 1;
        for ((_, ms), t) in self.passes.iter_mut().zip(timings) {
            *ms += SMOOTHING * (t.milliseconds - *ms);
        }
    }

    pub fn record_viewer_frame(&mut self, ms: f64) {
        self.viewer_frame_ms = if self.viewer_frame_ms == 0.0 { ms } else { self.viewer_frame_ms + SMOOTHING * (ms - self.viewer_frame_ms) };
    }

    /// The sum of the passes: what `penumbra bench` calls the frame.
    pub fn frame_ms(&self) -> f64 {
        self.passes.iter().map(|(_, ms)| ms).sum()
    }

    pub fn show(&mut self, ui: &mut egui::Ui) {
        let now = std::time::Instant::now();
        let due = self.shown_at.is_none_or(|at| now.duration_since(at) >= REFRESH && self.frames_since >= REFRESH_FRAMES);
        if due || self.shown.0.len() != self.passes.len() {
            self.shown = (self.passes.clone(), self.frame_ms(), self.viewer_frame_ms);
            self.shown_at = Some(now);
            self.frames_since = 0;
        }
        let (passes, frame_ms, viewer_ms) = (&self.shown.0, self.shown.1, self.shown.2);
        let fps = if viewer_ms > 0.0 { 1000.0 / viewer_ms } else { 0.0 };
        ui.label(format!("frame {frame_ms:.1} ms (passes) · viewer {viewer_ms:.1} ms, {fps:.1} fps"));
        let longest = passes.iter().map(|(_, ms)| *ms).fold(1e-3, f64::max);
        let row = 16.0;
        let width = ui.available_width();
        let (rect, _) = ui.allocate_exact_size(egui::vec2(width, row * passes.len() as f32), egui::Sense::hover());
        let painter = ui.painter_at(rect);
        let text = ui.visuals().text_color();
        let bar = ui.visuals().selection.bg_fill;
        for (i, (label, ms)) in passes.iter().enumerate() {
            let top = rect.top() + i as f32 * row;
            let length = (ms / longest) as f32 * width;
            painter.rect_filled(egui::Rect::from_min_size(egui::pos2(rect.left(), top + 1.0), egui::vec2(length, row - 2.0)), 2.0, bar);
            painter.text(egui::pos2(rect.left() + 3.0, top + row / 2.0), egui::Align2::LEFT_CENTER, format!("{label}  {ms:.2} ms"), egui::FontId::monospace(11.0), text);
        }
    }
}
