//! The controls panel (technique, parameters, view, camera, lights, split, timings) and the
//! viewport's pointer and keys: one egui pass that records what the user asked for in the
//! [`Model`], for the viewer's loop to act on.

use super::*;

/// The controls panel and the viewport's pointer and keys.
pub(super) fn draw_ui(ui: &mut egui::Ui, model: &mut Model, seconds: f32) {
    egui::Panel::left("controls").exact_size(PANEL_WIDTH).resizable(false).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| controls(ui, model));
    });
    let ppp = ui.ctx().pixels_per_point();
    let rect = ui.available_rect_before_wrap();
    model.viewport_origin = [(rect.min.x * ppp).round().max(0.0) as u32, (rect.min.y * ppp).round().max(0.0) as u32];
    model.viewport_size = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
    let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
    viewport_input(ui, model, &response, seconds);
    let dropped: Vec<PathBuf> = ui.ctx().input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
    if let Some(path) = dropped.into_iter().next() {
        model.requests.load = Some(path);
    }
}

fn viewport_input(ui: &egui::Ui, model: &mut Model, response: &egui::Response, seconds: f32) {
    let (shift, scroll) = ui.input(|i| (i.modifiers.shift, i.smooth_scroll_delta.y));
    let delta = response.drag_delta();
    let ctrl = ui.input(|i| i.modifiers.ctrl);
    if let Some(split) = &mut model.split
        && split.drag(response)
    {
        // The drag moves the divider, not the camera.
    } else if ctrl && model.lights.dragged.is_some() && response.dragged_by(egui::PointerButton::Primary) {
        let (ws_right, ws_up) = model.camera.ws_axes();
        let height = response.rect.height();
        let camera = &model.camera;
        model.lights.drag(delta.x, delta.y, ws_right, ws_up, |p| camera.metres_per_point(p, height));
    } else if response.dragged_by(egui::PointerButton::Middle) || response.dragged_by(egui::PointerButton::Secondary) || (shift && response.dragged_by(egui::PointerButton::Primary)) {
        model.camera.pan(delta.x, delta.y, response.rect.height());
    } else if response.dragged_by(egui::PointerButton::Primary) {
        model.camera.drag(delta.x, delta.y);
    }
    if response.hovered() && scroll != 0.0 {
        model.camera.zoom(scroll / 50.0);
    }
    if ui.ctx().egui_wants_keyboard_input() {
        return;
    }
    let (reset, frame, shot, fly) = ui.input(|i| {
        let axis = |plus: egui::Key, minus: egui::Key| i.key_down(plus) as i32 as f32 - i.key_down(minus) as i32 as f32;
        (
            i.key_pressed(egui::Key::R),
            i.key_pressed(egui::Key::F),
            i.key_pressed(egui::Key::P) || i.key_pressed(egui::Key::F12),
            [axis(egui::Key::W, egui::Key::S), axis(egui::Key::D, egui::Key::A), axis(egui::Key::E, egui::Key::Q)],
        )
    });
    if reset {
        model.camera.reset();
    }
    if frame {
        model.camera.frame_scene();
    }
    if shot {
        model.requests.screenshot = true;
    }
    if model.camera.mode == Mode::Fly {
        model.camera.fly(fly[0], fly[1], fly[2], seconds);
    }
}

fn controls(ui: &mut egui::Ui, model: &mut Model) {
    ui.heading("penumbra view");
    ui.label(format!("scene: {}", model.scene_arg));
    ui.separator();
    let current = model.values.desc;
    egui::ComboBox::from_label("technique").selected_text(current.name).show_ui(ui, |ui| {
        for desc in REGISTRY {
            if ui.selectable_label(desc.name == current.name, desc.name).on_hover_text(desc.description).clicked() && desc.name != current.name {
                model.values = ParamValues::new(desc, &[]);
                model.requests.rebuild_technique = true;
            }
        }
    });
    ui.label(egui::RichText::new(current.description).small());
    if !current.params.is_empty() {
        egui::CollapsingHeader::new("parameters").default_open(true).show(ui, |ui| {
            if parameter_widgets(ui, &mut model.values).0 {
                model.requests.rebuild_technique = true;
            }
        });
    }
    ui.separator();
    // The ambient sky and its occlusion: the S of the ambient light.
    let ambient = ui.add(egui::Slider::new(&mut model.ambient, 0.0..=10.0).text("ambient sky").clamping(egui::SliderClamping::Always));
    ambient.on_hover_text("the uniform sky's radiance (--ambient): every point reflects ρ · ambient · AO");
    let ao = model.ao.desc;
    egui::ComboBox::from_label("ambient occlusion").selected_text(ao.name).show_ui(ui, |ui| {
        for desc in penumbra::ambient_occlusion::AO_REGISTRY {
            if ui.selectable_label(desc.name == ao.name, desc.name).on_hover_text(desc.description).clicked() && desc.name != ao.name {
                model.ao = crate::widgets::AoValues::new(desc, &[]);
                model.requests.rebuild_ao = true;
            }
        }
    });
    if !ao.params.is_empty() {
        egui::CollapsingHeader::new("ambient occlusion parameters").default_open(false).show(ui, |ui| {
            if crate::widgets::ao_widgets(ui, &mut model.ao) {
                model.requests.rebuild_ao = true;
            }
        });
    }
    if let Some(error) = &model.error {
        ui.colored_label(egui::Color32::from_rgb(255, 110, 110), error);
    }
    if let Some(message) = &model.message {
        ui.label(egui::RichText::new(message).small());
    }
    ui.separator();
    ui.horizontal(|ui| {
        ui.label("view");
        let mut view = model.view;
        egui::ComboBox::from_id_salt("view").selected_text(view_name(view)).show_ui(ui, |ui| {
            ui.selectable_value(&mut view, View::Radiance, view_name(View::Radiance));
            for l in 0..model.light_count {
                ui.selectable_value(&mut view, View::Visibility(l), view_name(View::Visibility(l)));
            }
            ui.selectable_value(&mut view, View::AmbientOcclusion, view_name(View::AmbientOcclusion)).on_hover_text("AO of the ambient sky: white sees the whole sky");
            for aov in current.debug_aovs {
                ui.selectable_value(&mut view, View::DebugAov(aov.name), view_name(View::DebugAov(aov.name))).on_hover_text(aov.doc);
            }
            for l in 0..model.light_count {
                ui.selectable_value(&mut view, View::Error(l), view_name(View::Error(l)))
                    .on_hover_text("the reference traces this frame's points in the background; blue: falsely shadowed, red: falsely lit");
            }
        });
        if view != model.view {
            model.view = view;
            model.requests.rerender = true;
        }
    });
    if let View::Error(_) = model.view {
        match &model.job {
            Some(job) if !job.poll_done() => {
                ui.add(egui::ProgressBar::new(job.progress()).show_percentage().text("tracing the reference"));
            }
            _ => {}
        }
        if let Some(status) = &model.error_status {
            ui.label(status);
        }
    } else {
        // Nothing traces while the error view is off.
        model.job = None;
    }
    ui.add(egui::Slider::new(&mut model.exposure, 0.01..=100.0).logarithmic(true).text("exposure"));
    ui.separator();
    ui.horizontal(|ui| {
        ui.label("camera");
        ui.radio_value(&mut model.camera.mode, Mode::Orbit, "orbit");
        ui.radio_value(&mut model.camera.mode, Mode::Fly, "fly");
    });
    let mut fov = model.camera.fov_degrees;
    if ui.add(egui::Slider::new(&mut fov, 5.0..=150.0).text("fov °")).changed() {
        model.camera.set_fov(fov);
    }
    ui.horizontal(|ui| {
        if ui.button("reset (R)").clicked() {
            model.camera.reset();
        }
        if ui.button("frame scene (F)").clicked() {
            model.camera.frame_scene();
        }
        if ui.button("screenshot (P)").clicked() {
            model.requests.screenshot = true;
        }
    });
    ui.label(egui::RichText::new("drag: orbit / turn · shift- or right-drag: pan · scroll: zoom · fly: W A S D Q E · drop a .gltf/.glb/.obj/.ply to load it").small());
    ui.checkbox(&mut model.continuous, "render every frame (live timings)");
    egui::CollapsingHeader::new("lights").show(ui, |ui| model.lights.show(ui, &model.ws_bounds));
    egui::CollapsingHeader::new("split view").show(ui, |ui| {
        let mut on = model.split.is_some();
        if ui.checkbox(&mut on, "side by side with (right of the divider):").changed() {
            model.split = on.then(|| Split::new(model.values.clone()));
        }
        if let Some(split) = &mut model.split {
            split.controls(ui);
        }
    });
    ui.separator();
    model.timings.show(ui);
}

pub(super) fn view_name(view: View) -> String {
    match view {
        View::Radiance => "radiance".into(),
        View::Visibility(l) => format!("S_l, light {l}"),
        View::DebugAov(name) => format!("debug: {name}"),
        View::Error(l) => format!("ΔS vs reference, light {l}"),
        View::AmbientOcclusion => "AO of the ambient sky".into(),
    }
}

