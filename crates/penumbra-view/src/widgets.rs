//! A technique's parameters as widgets, generated from their typed descriptions
//! ([`ParamDesc`]): a choice is a drop-down of its words, an integer or a number a slider over
//! its range, a flag a checkbox, text a text field. A new technique's parameters appear with no
//! viewer code.
//!
//! Values are kept as the text the command line takes (`KEY=VALUE`), so they go through the
//! same [`TechniqueDesc::parse`] as `--set`, with the same errors.

use penumbra::ambient_occlusion::AoDesc;
use penumbra::{ParamDesc, ParamKind, TechniqueDesc};

/// The widget a parameter kind is shown as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WidgetKind {
    DropDown,
    Slider,
    Checkbox,
    TextField,
}

pub fn widget_kind(kind: &ParamKind) -> WidgetKind {
    match kind {
        ParamKind::Choice(_) => WidgetKind::DropDown,
        ParamKind::Int { .. } | ParamKind::Float { .. } => WidgetKind::Slider,
        ParamKind::Bool => WidgetKind::Checkbox,
        ParamKind::Text => WidgetKind::TextField,
    }
}

/// One technique's parameter values as text, in its declaration order.
#[derive(Clone)]
pub struct ParamValues {
    pub desc: &'static TechniqueDesc,
    values: Vec<String>,
}

impl ParamValues {
    /// The defaults, with `sets` (`KEY=VALUE` pairs) over them; keys the technique does not
    /// declare are kept out here and reported by [`ParamValues::assignments`]' parse.
    pub fn new(desc: &'static TechniqueDesc, sets: &[(String, String)]) -> ParamValues {
        ParamValues { desc, values: initial_values(desc.params, sets) }
    }

    /// The parameters that differ from their defaults, as `--set` would give them.
    pub fn assignments(&self) -> Vec<(String, String)> {
        changed_values(self.desc.params, &self.values)
    }

    pub fn value(&self, key: &str) -> Option<&str> {
        self.desc.params.iter().position(|p| p.key == key).map(|i| self.values[i].as_str())
    }

    pub fn set(&mut self, key: &str, value: &str) -> bool {
        match self.desc.params.iter().position(|p| p.key == key) {
            Some(i) => {
                self.values[i] = value.to_string();
                true
            }
            None => false,
        }
    }
}

/// Draws every parameter of `values`' technique; returns whether a value changed and, for
/// each parameter, the widget drawn for it (what the coverage test checks).
pub fn parameter_widgets(ui: &mut egui::Ui, values: &mut ParamValues) -> (bool, Vec<(&'static str, WidgetKind)>) {
    parameter_grid(ui, ("params", values.desc.name), values.desc.params, &mut values.values)
}

/// The ambient-occlusion method's parameter values as text (`--set ao.KEY=VALUE` without the
/// prefix), in its declaration order.
#[derive(Clone)]
pub struct AoValues {
    pub desc: &'static AoDesc,
    values: Vec<String>,
}

impl AoValues {
    pub fn new(desc: &'static AoDesc, sets: &[(String, String)]) -> AoValues {
        AoValues { desc, values: initial_values(desc.params, sets) }
    }

    /// The parameters that differ from their defaults, keys without `ao.`.
    pub fn assignments(&self) -> Vec<(String, String)> {
        changed_values(self.desc.params, &self.values)
    }
}

/// The defaults of `params`, with the last of `sets` for a key over its default.
fn initial_values(params: &[ParamDesc], sets: &[(String, String)]) -> Vec<String> {
    params.iter().map(|p| sets.iter().rev().find(|(k, _)| k == p.key).map_or_else(|| p.default.to_string(), |(_, v)| v.clone())).collect()
}

/// The `KEY=VALUE` pairs of `values` that differ from their parameters' defaults.
fn changed_values(params: &[ParamDesc], values: &[String]) -> Vec<(String, String)> {
    params.iter().zip(values).filter(|(p, v)| p.default != v.as_str()).map(|(p, v)| (p.key.to_string(), v.clone())).collect()
}

/// Draws every parameter of the ambient-occlusion method; returns whether a value changed.
pub fn ao_widgets(ui: &mut egui::Ui, values: &mut AoValues) -> bool {
    parameter_grid(ui, ("ao params", values.desc.name), values.desc.params, &mut values.values).0
}

/// One row per parameter, its widget beside its key: whether a value changed, and the widget
/// drawn for each parameter.
fn parameter_grid(ui: &mut egui::Ui, id: (&str, &str), params: &'static [ParamDesc], values: &mut [String]) -> (bool, Vec<(&'static str, WidgetKind)>) {
    let mut changed = false;
    let mut drawn = Vec::new();
    egui::Grid::new(id).num_columns(2).striped(true).show(ui, |ui| {
        for (param, value) in params.iter().zip(values.iter_mut()) {
            ui.label(param.key).on_hover_text(param.doc);
            let response = parameter_widget(ui, param, value);
            changed |= response.changed();
            response.on_hover_text(format!("{}\n{}", param.kind, param.doc));
            drawn.push((param.key, widget_kind(&param.kind)));
            ui.end_row();
        }
    });
    (changed, drawn)
}

fn parameter_widget(ui: &mut egui::Ui, param: &ParamDesc, value: &mut String) -> egui::Response {
    match param.kind {
        ParamKind::Choice(words) => {
            let mut response = egui::ComboBox::from_id_salt(("param", param.key)).selected_text(value.as_str()).show_ui(ui, |ui| {
                words.iter().map(|w| ui.selectable_value(value, w.to_string(), *w)).reduce(|a, b| a | b)
            });
            if response.inner.flatten().is_some_and(|r| r.changed()) {
                response.response.mark_changed();
            }
            response.response
        }
        ParamKind::Int { min, max } => {
            // A value the slider cannot show (typed on the command line out of range) is
            // shown at the default; parse reports the typed one.
            let mut number: i64 = value.parse().unwrap_or_else(|_| param.default.parse().unwrap_or(min));
            let response = ui.add(egui::Slider::new(&mut number, min..=max).logarithmic(wide(min as f64, max as f64)).clamping(egui::SliderClamping::Always));
            if response.changed() {
                *value = number.to_string();
            }
            response
        }
        ParamKind::Float { min, max } => {
            let mut number: f64 = value.parse().unwrap_or_else(|_| param.default.parse().unwrap_or(min));
            let response = ui.add(egui::Slider::new(&mut number, min..=max).logarithmic(wide(min, max)).clamping(egui::SliderClamping::Always));
            if response.changed() {
                *value = number.to_string();
            }
            response
        }
        ParamKind::Bool => {
            let mut flag = matches!(value.as_str(), "true" | "1" | "on" | "yes");
            let response = ui.checkbox(&mut flag, "");
            if response.changed() {
                *value = flag.to_string();
            }
            response
        }
        ParamKind::Text => ui.text_edit_singleline(value),
    }
}

/// Ranges over several decades (a tolerance from 10⁻⁹, a sample count to 4096) are easier to
/// set on a logarithmic slider.
fn wide(min: f64, max: f64) -> bool {
    min >= 0.0 && max > 100.0 * min.max(1e-3)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs one egui pass without a window and draws every registered technique's panel.
    #[test]
    fn generated_widgets_cover_every_parameter_of_every_technique() {
        let ctx = egui::Context::default();
        for desc in penumbra::REGISTRY {
            let mut values = ParamValues::new(desc, &[]);
            let mut drawn = Vec::new();
            let mut output = ctx.run_ui(egui::RawInput::default(), |ui| {
                drawn = parameter_widgets(ui, &mut values).1;
            });
            // No window to upload the font atlas to.
            output.textures_delta.clear();
            let keys: Vec<&str> = desc.params.iter().map(|p| p.key).collect();
            assert_eq!(drawn.iter().map(|(k, _)| *k).collect::<Vec<_>>(), keys, "{}: a parameter has no widget", desc.name);
            for (param, (_, kind)) in desc.params.iter().zip(&drawn) {
                let expected = match param.kind {
                    ParamKind::Choice(_) => WidgetKind::DropDown,
                    ParamKind::Int { .. } | ParamKind::Float { .. } => WidgetKind::Slider,
                    ParamKind::Bool => WidgetKind::Checkbox,
                    ParamKind::Text => WidgetKind::TextField,
                };
                assert_eq!(*kind, expected, "{}.{}", desc.name, param.key);
            }
            // Untouched widgets leave the defaults, which parse.
            assert!(values.assignments().is_empty(), "{}: {:?}", desc.name, values.assignments());
            desc.parse(&values.assignments()).unwrap_or_else(|e| panic!("{}: {e}", desc.name));
        }
    }

    /// Every ambient-occlusion method's panel draws, and untouched its defaults parse.
    #[test]
    fn every_ambient_occlusion_method_has_its_widgets() {
        let ctx = egui::Context::default();
        for desc in penumbra::ambient_occlusion::AO_REGISTRY {
            let mut values = AoValues::new(desc, &[]);
            let mut output = ctx.run_ui(egui::RawInput::default(), |ui| {
                assert!(!ao_widgets(ui, &mut values));
            });
            output.textures_delta.clear();
            assert!(values.assignments().is_empty());
            desc.parse(&values.assignments()).unwrap_or_else(|e| panic!("{}: {e}", desc.name));
        }
    }

    #[test]
    fn values_are_the_command_line_text() {
        let desc = penumbra::registry::find("shadow_map").unwrap();
        let mut values = ParamValues::new(desc, &[("filter".into(), "pcf".into())]);
        assert_eq!(values.value("filter"), Some("pcf"));
        assert!(values.set("taps", "5"));
        assert!(!values.set("nope", "1"));
        // The same rule error as `--set filter=pcf --set taps=5`.
        let cli = desc.parse(&[("filter".into(), "pcf".into()), ("taps".into(), "5".into())]).unwrap_err().to_string();
        assert_eq!(desc.parse(&values.assignments()).unwrap_err().to_string(), cli);
    }
}
