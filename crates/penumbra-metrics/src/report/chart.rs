//! The summary's inline SVG: one horizontal bar panel per headline metric, techniques as rows.

use super::html::{PALETTE, escape};

/// One panel: a metric's value per technique (lower is better) and its formatted labels.
pub(super) struct Panel {
    /// SVG markup made by this crate (it may hold a `<tspan>`), never input text.
    pub title: &'static str,
    pub values: Vec<f64>,
    pub labels: Vec<String>,
}

const NAME_WIDTH: f64 = 160.0;
const PANEL_WIDTH: f64 = 210.0;
const PANEL_GAP: f64 = 22.0;
/// Room right of the longest bar for its value label.
const LABEL_ROOM: f64 = 78.0;
const TOP: f64 = 30.0;
const ROW: f64 = 24.0;
const BAR: f64 = 14.0;
/// Longest technique name drawn before it is cut with an ellipsis.
const NAME_CHARS: usize = 22;

/// The chart as an `<svg>` element sized to its content; bars share colours with the table.
pub(super) fn summary_chart(names: &[String], panels: &[Panel]) -> String {
    let width = NAME_WIDTH + panels.len() as f64 * (PANEL_WIDTH + PANEL_GAP);
    let height = TOP + names.len() as f64 * ROW + 6.0;
    let mut svg = format!(
        "<svg data-chart=\"summary\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" \
         role=\"img\" aria-label=\"headline metrics per technique, lower is better\">\n"
    );
    for (row, name) in names.iter().enumerate() {
        let y = TOP + row as f64 * ROW + BAR - 2.0;
        let short: String = if name.chars().count() > NAME_CHARS {
            name.chars().take(NAME_CHARS - 1).chain(std::iter::once('…')).collect()
        } else {
            name.clone()
        };
        svg += &format!(
            "<text x=\"{x}\" y=\"{y}\" text-anchor=\"end\" font-size=\"13\" fill=\"#1d2330\">{}<title>{}</title></text>\n",
            escape(&short),
            escape(name),
            x = NAME_WIDTH - 10.0,
        );
    }
    for (k, panel) in panels.iter().enumerate() {
        svg += &panel_svg(NAME_WIDTH + k as f64 * (PANEL_WIDTH + PANEL_GAP), panel, names);
    }
    svg + "</svg>\n"
}

fn panel_svg(x0: f64, panel: &Panel, names: &[String]) -> String {
    let finite = |v: f64| if v.is_finite() { v.max(0.0) } else { 0.0 };
    let max = panel.values.iter().copied().map(finite).fold(0.0, f64::max);
    let best = panel.values.iter().copied().fold(f64::INFINITY, f64::min);
    let bottom = TOP + names.len() as f64 * ROW - 4.0;
    let mut s = format!(
        "<text x=\"{x0}\" y=\"16\" font-size=\"13\" font-weight=\"600\" fill=\"#5d6678\">{}</text>\n\
         <line x1=\"{x0}\" y1=\"{top}\" x2=\"{x0}\" y2=\"{bottom}\" stroke=\"#b8bfcc\"/>\n",
        panel.title,
        top = TOP - 4.0,
    );
    for (row, (&v, label)) in panel.values.iter().zip(&panel.labels).enumerate() {
        let len = if max > 0.0 { (PANEL_WIDTH - LABEL_ROOM) * finite(v) / max } else { 0.0 };
        let y = TOP + row as f64 * ROW;
        let is_best = names.len() > 1 && v == best;
        let (weight, ink) = if is_best { ("700", "#17602a") } else { ("400", "#1d2330") };
        s += &format!(
            "<rect x=\"{x0}\" y=\"{y}\" width=\"{len:.1}\" height=\"{BAR}\" rx=\"2\" fill=\"{colour}\">\
             <title>{name}: {label}</title></rect>\n\
             <text x=\"{tx:.1}\" y=\"{ty}\" font-size=\"12\" font-weight=\"{weight}\" fill=\"{ink}\">{label}</text>\n",
            colour = PALETTE[row % PALETTE.len()],
            name = escape(&names[row]),
            label = escape(label),
            tx = x0 + len + 5.0,
            ty = y + BAR - 3.0,
        );
    }
    s
}
