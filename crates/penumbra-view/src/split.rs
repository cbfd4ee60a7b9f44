//! Side by side: a second technique (or another variant of the same one) on the same frame,
//! right of a draggable divider. Both are built over the one renderer, so they shade the same
//! G-buffer points; the first's radiance is copied aside before the second's frame overwrites
//! the radiance target.

use crate::widgets::{ParamValues, parameter_widgets};
use penumbra::{BuiltTechnique, REGISTRY, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_gpu::wgpu;

pub struct Split {
    pub values: ParamValues,
    /// The divider, as a fraction of the viewport's width from its left edge.
    pub divider: f32,
    /// A drag that started on the divider moves it rather than the camera.
    pub dragging: bool,
    /// The technique or a parameter changed: build it again.
    pub rebuild: bool,
    pub error: Option<String>,
}

/// How close to the divider (points) a drag grabs it.
const GRAB: f32 = 6.0;

impl Split {
    pub fn new(values: ParamValues) -> Split {
        Split { values, divider: 0.5, dragging: false, rebuild: true, error: None }
    }

    /// Builds the right-hand technique; its error goes under the split controls.
    pub fn build<'r>(&mut self, renderer: &'r Renderer<'_>) -> Option<BuiltTechnique<'r>> {
        self.rebuild = false;
        let desc = self.values.desc;
        match desc.parse(&self.values.assignments()).map_err(penumbra::Error::from).and_then(|params| desc.build(params, renderer)) {
            Ok(technique) => {
                self.error = None;
                Some(technique)
            }
            Err(e) => {
                self.error = Some(format!("error: {e}"));
                None
            }
        }
    }

    /// The divider's viewport column for a viewport `width` pixels wide.
    pub fn column(&self, width: u32) -> u32 {
        (self.divider.clamp(0.0, 1.0) * width as f32).round() as u32
    }

    /// A viewport drag: grabs the divider when it starts within reach of it and moves it while
    /// held; returns whether the drag is the divider's.
    pub fn drag(&mut self, response: &egui::Response) -> bool {
        let rect = response.rect;
        if response.drag_started()
            && let Some(pos) = response.interact_pointer_pos()
        {
            self.dragging = (pos.x - (rect.left() + self.divider * rect.width())).abs() <= GRAB;
        }
        if self.dragging && response.dragged() {
            self.divider = (self.divider + response.drag_delta().x / rect.width().max(1.0)).clamp(0.0, 1.0);
        }
        let grabbed = self.dragging;
        if response.drag_stopped() {
            self.dragging = false;
        }
        grabbed
    }

    pub fn controls(&mut self, ui: &mut egui::Ui) {
        ui.push_id("split", |ui| {
            let current = self.values.desc;
            egui::ComboBox::from_id_salt("split technique").selected_text(current.name).show_ui(ui, |ui| {
                for desc in REGISTRY {
                    if ui.selectable_label(desc.name == current.name, desc.name).on_hover_text(desc.description).clicked() && desc.name != current.name {
                        self.values = ParamValues::new(desc, &[]);
                        self.rebuild = true;
                    }
                }
            });
            if parameter_widgets(ui, &mut self.values).0 {
                self.rebuild = true;
            }
            if let Some(error) = &self.error {
                ui.colored_label(egui::Color32::from_rgb(255, 110, 110), error);
            }
        });
    }
}

/// Keeps the left technique's radiance (just rendered into the radiance target) in `left`
/// before the right one renders over it.
pub fn keep_left(gpu: &GpuContext, renderer: &Renderer<'_>, left: &mut Option<(wgpu::Texture, wgpu::TextureView)>) -> wgpu::TextureView {
    let radiance = &renderer.targets.radiance;
    let (texture, view) = left.get_or_insert_with(|| {
        let usage = wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING;
        let texture = penumbra_gpu::texture_2d(&gpu.device, "split left", [radiance.width(), radiance.height()], 1, radiance.format(), usage);
        let view = texture.create_view(&Default::default());
        (texture, view)
    });
    let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("split left") });
    encoder.copy_texture_to_texture(radiance.as_image_copy(), texture.as_image_copy(), radiance.size());
    gpu.queue.submit([encoder.finish()]);
    view.clone()
}
