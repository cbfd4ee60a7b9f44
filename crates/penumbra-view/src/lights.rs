//! The lights panel: each light on or off, a punctual light's intensity scaled and its
//! position or direction moved. Edits apply to the scene's own lights when the next renderer
//! is made (the lights are uploaded with the scene). An area light's shape is its emitter
//! mesh's, so it is only switched on or off, and its mesh keeps glowing when off.

use glam::Vec3;
use penumbra_scene::{Bounds, Light, LightKind};

/// One light's edit.
#[derive(Clone, Debug, PartialEq)]
struct Edit {
    enabled: bool,
    /// Intensity (irradiance for a sun) × this.
    scale: f32,
    /// A point or spot light's position, world space.
    ws_position: Option<Vec3>,
    /// A sun's or spot's direction toward the light as (azimuth around +Y from +Z, elevation),
    /// degrees.
    toward_light: Option<(f32, f32)>,
}

pub struct LightEdits {
    original: Vec<Light>,
    /// The edits that leave each light as it is.
    initial: Vec<Edit>,
    edits: Vec<Edit>,
    /// Counts changes, so the viewer knows when its renderer's lights are stale.
    pub version: u64,
    /// The light a Ctrl-drag in the viewport moves.
    pub dragged: Option<usize>,
}

fn angles(ws_toward: Vec3) -> (f32, f32) {
    let d = ws_toward.normalize();
    (d.x.atan2(d.z).to_degrees(), d.y.clamp(-1.0, 1.0).asin().to_degrees())
}

fn direction((azimuth, elevation): (f32, f32)) -> Vec3 {
    let (sa, ca) = azimuth.to_radians().sin_cos();
    let (se, ce) = elevation.to_radians().sin_cos();
    Vec3::new(ce * sa, se, ce * ca)
}

impl LightEdits {
    pub fn new(lights: &[Light]) -> LightEdits {
        let edits: Vec<Edit> = lights
            .iter()
            .map(|light| {
                let (ws_position, toward_light) = match &light.kind {
                    LightKind::Directional { ws_direction, .. } => (None, Some(angles(-*ws_direction))),
                    LightKind::Point { ws_position, .. } => (Some(*ws_position), None),
                    LightKind::Spot { ws_position, ws_direction, .. } => (Some(*ws_position), Some(angles(-*ws_direction))),
                    LightKind::Area(_) => (None, None),
                };
                Edit { enabled: true, scale: 1.0, ws_position, toward_light }
            })
            .collect();
        LightEdits { original: lights.to_vec(), initial: edits.clone(), edits, version: 0, dragged: None }
    }

    /// Whether any light differs from the scene's.
    pub fn edited(&self) -> bool {
        self.edits != self.initial
    }

    /// The scene's lights as edited; lights switched off are left out.
    pub fn lights(&self) -> Vec<Light> {
        self.original
            .iter()
            .zip(self.edits.iter().zip(&self.initial))
            .filter(|(_, (e, _))| e.enabled)
            .map(|(light, (edit, initial))| {
                // Untouched lights are the scene's to the bit (angles would round them).
                let mut light = light.clone();
                if edit == initial {
                    return light;
                }
                match &mut light.kind {
                    LightKind::Directional { ws_direction, irradiance } => {
                        *irradiance *= edit.scale;
                        *ws_direction = -direction(edit.toward_light.expect("a sun has a direction"));
                    }
                    LightKind::Point { ws_position, intensity } => {
                        *intensity *= edit.scale;
                        *ws_position = edit.ws_position.expect("a point light has a position");
                    }
                    LightKind::Spot { ws_position, ws_direction, intensity, .. } => {
                        *intensity *= edit.scale;
                        *ws_position = edit.ws_position.expect("a spot has a position");
                        *ws_direction = -direction(edit.toward_light.expect("a spot has a direction"));
                    }
                    LightKind::Area(_) => {}
                }
                light
            })
            .collect()
    }

    /// A Ctrl-drag of `(dx, dy)` points in the viewport: the chosen light's position moves in the
    /// view plane by `metres_per_point` at its depth (`ws_right`, `ws_up` the camera's axes), a
    /// sun's direction turns by a third of a degree per point.
    pub fn drag(&mut self, dx: f32, dy: f32, ws_right: Vec3, ws_up: Vec3, metres_per_point: impl Fn(Vec3) -> f32) {
        let Some(edit) = self.dragged.and_then(|i| self.edits.get_mut(i)) else { return };
        if (dx == 0.0 && dy == 0.0) || !edit.enabled {
            return;
        }
        if let Some(p) = &mut edit.ws_position {
            *p += metres_per_point(*p) * (dx * ws_right - dy * ws_up);
        } else if let Some((azimuth, elevation)) = &mut edit.toward_light {
            *azimuth = (*azimuth + dx / 3.0 + 180.0).rem_euclid(360.0) - 180.0;
            *elevation = (*elevation - dy / 3.0).clamp(-89.0, 89.0);
        } else {
            return;
        }
        self.version += 1;
    }

    /// The panel; drags move positions by a fraction of the scene's size.
    pub fn show(&mut self, ui: &mut egui::Ui, ws_bounds: &Bounds) {
        let before = self.edits.clone();
        let speed = 0.005 * ws_bounds.extent().length().max(1.0) as f64;
        for (i, (light, edit)) in self.original.iter().zip(&mut self.edits).enumerate() {
            ui.push_id(("light", i), |ui| {
                let dragged = &mut self.dragged;
                ui.horizontal(|ui| {
                    ui.checkbox(&mut edit.enabled, format!("{i}: {}", light.name));
                    if !matches!(light.kind, LightKind::Area(_)) {
                        let mut chosen = *dragged == Some(i);
                        if ui.checkbox(&mut chosen, "Ctrl-drag").on_hover_text("Ctrl-drag in the viewport moves this light (turns a sun)").changed() {
                            *dragged = chosen.then_some(i);
                        }
                    }
                });
                if !edit.enabled || matches!(light.kind, LightKind::Area(_)) {
                    return;
                }
                ui.add(egui::Slider::new(&mut edit.scale, 0.01..=100.0).logarithmic(true).text("intensity ×"));
                if let Some(p) = &mut edit.ws_position {
                    ui.horizontal(|ui| {
                        ui.label("position");
                        for c in [&mut p.x, &mut p.y, &mut p.z] {
                            ui.add(egui::DragValue::new(c).speed(speed));
                        }
                    });
                }
                if let Some((azimuth, elevation)) = &mut edit.toward_light {
                    ui.add(egui::Slider::new(azimuth, -180.0..=180.0).text("azimuth °"));
                    ui.add(egui::Slider::new(elevation, -89.0..=89.0).text("elevation °"));
                }
            });
        }
        if self.edits != before {
            self.version += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unedited_lights_are_the_scene_s_and_edits_apply() {
        let sun = Light { name: "sun".into(), kind: LightKind::Directional { ws_direction: Vec3::new(0.3, -1.0, 0.2).normalize(), irradiance: Vec3::ONE } };
        let point = Light { name: "bulb".into(), kind: LightKind::Point { ws_position: Vec3::new(1.0, 2.0, 3.0), intensity: Vec3::splat(5.0) } };
        let mut edits = LightEdits::new(&[sun.clone(), point.clone()]);
        let lights = edits.lights();
        assert!(!edits.edited());
        let LightKind::Directional { ws_direction, .. } = lights[0].kind else { panic!() };
        let LightKind::Directional { ws_direction: own, .. } = sun.kind else { panic!() };
        assert!(ws_direction.distance(own) < 1e-5);
        assert_eq!(lights[1], point);
        edits.edits[0].enabled = false;
        edits.edits[1].scale = 2.0;
        let lights = edits.lights();
        assert!(edits.edited() && lights.len() == 1);
        assert!(matches!(lights[0].kind, LightKind::Point { intensity, .. } if intensity == Vec3::splat(10.0)));

        // A Ctrl-drag moves the chosen point light in the view plane.
        edits.dragged = Some(1);
        let version = edits.version;
        edits.drag(10.0, 0.0, Vec3::X, Vec3::Y, |_| 0.1);
        assert_eq!(edits.version, version + 1);
        assert!(matches!(edits.lights()[0].kind, LightKind::Point { ws_position, .. } if ws_position.distance(Vec3::new(2.0, 2.0, 3.0)) < 1e-5));
    }
}
