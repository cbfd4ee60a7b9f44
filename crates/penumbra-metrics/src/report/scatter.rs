//! The error-versus-time charts: two panels of one point per ranked entry at (frame time, error)
//! on log axes, the Pareto front as a step line, and the baselines' frame times as dashed lines.
//! The techniques' chart has S_l RMSE and mean FLIP ([`SHADOWS`]); the ambient-occlusion
//! methods' has AO RMSE and MAE ([`AMBIENT_OCCLUSION`]), their points carried in the same
//! [`ErrorTimePoint`] fields (its first error in `visibility_rmse`, its second in `flip_mean`).

use super::error_time::{ErrorTimePoint, ErrorVsTime};
use super::html::{PALETTE, escape, fixed4, milliseconds};
use super::label_place::{Placed, Rect, place_labels, text_box};
use super::log_axis::LogAxis;

/// Errors below this are drawn on it: a log axis has no 0, and exact techniques score 0.
const ERROR_FLOOR: f64 = 1e-4;
const ERROR_FLOOR_TEXT: &str = "10<sup>−4</sup>";
/// Frame times below this [ms] are drawn on it.
const TIME_FLOOR_MS: f64 = 1e-3;

const LEFT: f64 = 52.0;
const PLOT_WIDTH: f64 = 460.0;
const PLOT_HEIGHT: f64 = 320.0;
const PANEL_GAP: f64 = 28.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 42.0;
const RADIUS: f64 = 5.0;
/// Gap between the frame and the axes' ends [px].
const INSET: f64 = 12.0;
/// A label farther than this from its point's edge gets a leader line [px].
const LEADER_FROM: f64 = 6.0;
/// Longest point label drawn before it is cut with an ellipsis (the full one is its tooltip).
const LABEL_CHARS: usize = 32;
const INK: &str = "#1d2330";
const MUTED: &str = "#5d6678";

/// One panel: its title (SVG markup made here), an entry's error and whether it is on the front.
struct Panel {
    title: &'static str,
    metric: &'static str,
    error: fn(&ErrorTimePoint) -> f64,
    on_front: fn(&ErrorTimePoint) -> bool,
}

/// One chart: its SVG id, what a screen reader hears, its two panels and what its baselines are.
pub(super) struct Chart {
    id: &'static str,
    aria: &'static str,
    panels: [Panel; 2],
    baseline: &'static str,
}

/// The techniques' chart.
pub(super) const SHADOWS: Chart = Chart {
    id: "error-vs-time",
    aria: "error against frame time per technique, log axes, lower left is better",
    panels: [
        Panel {
            title: "S<tspan baseline-shift=\"sub\" font-size=\"10\">l</tspan> RMSE against frame time",
            metric: "S_l RMSE",
            error: |p| p.visibility_rmse,
            on_front: |p| p.pareto_rmse,
        },
        Panel { title: "mean FLIP against frame time", metric: "mean FLIP", error: |p| p.flip_mean, on_front: |p| p.pareto_flip },
    ],
    baseline: "Dashed: the frame of a baseline, which casts no shadows.",
};

/// The ambient-occlusion methods' chart.
pub(super) const AMBIENT_OCCLUSION: Chart = Chart {
    id: "ao-error-vs-time",
    aria: "ambient-occlusion error against frame time per method, log axes, lower left is better",
    panels: [
        Panel { title: "AO RMSE against frame time", metric: "AO RMSE", error: |p| p.visibility_rmse, on_front: |p| p.pareto_rmse },
        Panel { title: "AO MAE against frame time", metric: "AO MAE", error: |p| p.flip_mean, on_front: |p| p.pareto_flip },
    ],
    baseline: "Dashed: the frame without ambient occlusion.",
};

/// What every panel shares: the points, their drawn labels and the time axis.
struct Frame<'a> {
    data: &'a ErrorVsTime,
    labels: Vec<String>,
    time: LogAxis,
}

/// The chart with its caption as a `<figure>`, or nothing without a ranked entry.
pub(super) fn error_time_figure(data: &ErrorVsTime, chart: &Chart) -> String {
    let times = data.points.iter().map(|p| p.frame_ms).chain(data.baselines.iter().map(|b| b.frame_ms));
    let Some(time) = LogAxis::covering(times.map(|t| t.max(TIME_FLOOR_MS))) else {
        return String::new();
    };
    let (labels, common) = point_labels(&data.points);
    let frame = Frame { data, labels, time };
    let width = chart.panels.len() as f64 * (LEFT + PLOT_WIDTH + PANEL_GAP);
    let height = TOP + PLOT_HEIGHT + BOTTOM;
    let mut svg = format!(
        "<svg id=\"{id}\" data-chart=\"{id}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" \
         height=\"{height}\" viewBox=\"0 0 {width} {height}\" role=\"img\" aria-label=\"{aria}\">\n",
        id = chart.id,
        aria = chart.aria,
    );
    for (k, panel) in chart.panels.iter().enumerate() {
        svg += &panel_svg(&frame, panel, k as f64 * (LEFT + PLOT_WIDTH + PANEL_GAP));
    }
    svg += "</svg>\n";
    format!("<figure class=\"chart\" id=\"{}-figure\">\n{svg}<figcaption>{}</figcaption>\n</figure>\n", chart.id, caption(data, &common, chart))
}

fn caption(data: &ErrorVsTime, common: &[&str], chart: &Chart) -> String {
    let mut s = String::from(
        "Error against frame time (the total of the timed passes, as in the table), on log axes: lower left is \
         better. The black step line is each panel's Pareto front through the ringed entries, those that no \
         other entry beats in time or error while matching or beating them in the other.",
    );
    let floored = data.points.iter().any(|p| chart.panels.iter().any(|panel| (panel.error)(p) < ERROR_FLOOR));
    if floored {
        s += &format!(" Errors below {ERROR_FLOOR_TEXT} (an exact technique scores 0) are drawn at {ERROR_FLOOR_TEXT}.");
    }
    if data.points.iter().map(|p| p.frame_ms).chain(data.baselines.iter().map(|b| b.frame_ms)).any(|t| t < TIME_FLOOR_MS) {
        s += &format!(" Frame times below {} are drawn at it.", milliseconds(TIME_FLOOR_MS));
    }
    if !data.baselines.is_empty() {
        s += " ";
        s += chart.baseline;
    }
    if !common.is_empty() {
        s += &format!(" Every point is <code>{}</code>; the labels show the rest.", escape(&common.join(" ")));
    }
    s
}

/// The labels drawn beside the points: without the words every label shares (a sweep's
/// technique and fixed parameters), unless that would leave one empty; and those words.
fn point_labels(points: &[ErrorTimePoint]) -> (Vec<String>, Vec<&str>) {
    let words: Vec<Vec<&str>> = points.iter().map(|p| p.label.split_whitespace().collect()).collect();
    let mut common: Vec<&str> = match words.split_first() {
        Some((first, rest)) if !rest.is_empty() => first.iter().copied().filter(|w| rest.iter().all(|r| r.contains(w))).collect(),
        _ => Vec::new(),
    };
    if words.iter().any(|w| w.iter().all(|word| common.contains(word))) {
        common.clear();
    }
    let labels = words.iter().map(|w| shorten(&w.iter().copied().filter(|word| !common.contains(word)).collect::<Vec<_>>().join(" "))).collect();
    (labels, common)
}

/// A label cut to [`LABEL_CHARS`] in its middle: the technique's name stays at the front and
/// the last words (where a sweep's value is: `… samples=64`) at the end.
fn shorten(label: &str) -> String {
    let chars: Vec<char> = label.chars().collect();
    if chars.len() <= LABEL_CHARS {
        return label.to_string();
    }
    let tail = (LABEL_CHARS - 1) / 2;
    let head = LABEL_CHARS - 1 - tail;
    chars[..head].iter().chain(std::iter::once(&'…')).chain(&chars[chars.len() - tail..]).collect()
}

fn panel_svg(frame: &Frame<'_>, panel: &Panel, x0: f64) -> String {
    let error = |p: &ErrorTimePoint| (panel.error)(p).max(ERROR_FLOOR);
    let Some(axis) = LogAxis::covering(frame.data.points.iter().map(error)) else {
        return String::new();
    };
    let plot = Plot { left: x0 + LEFT, time: frame.time, error: axis };
    let mut s = format!(
        "<g class=\"panel\" data-metric=\"{metric}\">\n<text x=\"{x}\" y=\"18\" font-size=\"13\" font-weight=\"600\" \
         fill=\"{MUTED}\">{title}</text>\n<rect x=\"{x}\" y=\"{TOP}\" width=\"{PLOT_WIDTH}\" height=\"{PLOT_HEIGHT}\" \
         fill=\"#fbfbfc\" stroke=\"#b8bfcc\"/>\n",
        metric = panel.metric,
        x = plot.left,
        title = panel.title,
    );
    s += &plot.grid();
    for b in &frame.data.baselines {
        s += &plot.baseline(b.frame_ms.max(TIME_FLOOR_MS), &b.label);
    }
    let front: Vec<(f64, f64)> =
        frame.data.points.iter().filter(|p| (panel.on_front)(p)).map(|p| plot.at(p.frame_ms.max(TIME_FLOOR_MS), error(p))).collect();
    s += &step_line(front);
    let centres: Vec<(f64, f64)> = frame.data.points.iter().map(|p| plot.at(p.frame_ms.max(TIME_FLOOR_MS), error(p))).collect();
    let chars: Vec<usize> = frame.labels.iter().map(|l| l.chars().count()).collect();
    let bounds = Rect { x0: plot.left, y0: TOP, x1: plot.left + PLOT_WIDTH, y1: TOP + PLOT_HEIGHT };
    let baseline_names: Vec<Rect> = frame.data.baselines.iter().map(|b| plot.baseline_name(b.frame_ms.max(TIME_FLOOR_MS), &b.label)).collect();
    let places = place_labels(&centres, &chars, RADIUS, bounds, &baseline_names);
    for ((label, &centre), &place) in frame.labels.iter().zip(&centres).zip(&places) {
        s += &leader(centre, text_box(place, label.chars().count()));
    }
    for (((p, label), centre), place) in frame.data.points.iter().zip(&frame.labels).zip(centres).zip(places) {
        s += &point_svg(p, panel, centre);
        s += &format!(
            "<text x=\"{x:.1}\" y=\"{y:.1}\" text-anchor=\"{anchor}\" font-size=\"11\" fill=\"{INK}\">{label}</text>\n",
            x = place.x,
            y = place.y,
            anchor = place.anchor,
            label = escape(label),
        );
    }
    s + "</g>\n"
}

/// The front as a staircase: from each point across to the next one's time, then down to its
/// error (the edge of the region the front dominates).
fn step_line(mut front: Vec<(f64, f64)>) -> String {
    front.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let Some(((x, y), rest)) = front.split_first() else {
        return String::new();
    };
    let steps: String = rest.iter().map(|(x, y)| format!(" H {x:.1} V {y:.1}")).collect();
    format!("<path class=\"pareto\" d=\"M {x:.1} {y:.1}{steps}\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"1.5\"/>\n")
}

/// A panel's plotting area: screen positions from the two axes.
struct Plot {
    left: f64,
    time: LogAxis,
    error: LogAxis,
}

impl Plot {
    /// Inside the frame by [`INSET`], so points at an axis's ends (an error on the floor) stay
    /// off its edge with room for their labels.
    fn at(&self, time_ms: f64, error: f64) -> (f64, f64) {
        let (width, height) = (PLOT_WIDTH - 2.0 * INSET, PLOT_HEIGHT - 2.0 * INSET);
        (self.left + INSET + width * self.time.fraction(time_ms), TOP + INSET + height * (1.0 - self.error.fraction(error)))
    }

    /// Grid lines and labels at every tick, darker at decades, and the time axis's title.
    fn grid(&self) -> String {
        let mut s = String::new();
        let bottom = TOP + PLOT_HEIGHT;
        for tick in self.time.ticks() {
            let (x, _) = self.at(tick.value(), 1.0);
            s += &format!(
                "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{bottom}\" stroke=\"{}\"/>\
                 <text x=\"{x:.1}\" y=\"{ty}\" text-anchor=\"middle\" font-size=\"11\" fill=\"{MUTED}\">{}</text>\n",
                grid_ink(tick.is_decade()),
                tick.label(),
                ty = bottom + 15.0,
            );
        }
        for tick in self.error.ticks() {
            let (_, y) = self.at(1.0, tick.value());
            s += &format!(
                "<line x1=\"{x1}\" y1=\"{y:.1}\" x2=\"{x2}\" y2=\"{y:.1}\" stroke=\"{}\"/>\
                 <text x=\"{tx}\" y=\"{ty:.1}\" text-anchor=\"end\" font-size=\"11\" fill=\"{MUTED}\">{}</text>\n",
                grid_ink(tick.is_decade()),
                tick.label(),
                x1 = self.left,
                x2 = self.left + PLOT_WIDTH,
                tx = self.left - 5.0,
                ty = y + 4.0,
            );
        }
        s + &format!(
            "<text x=\"{x}\" y=\"{y}\" text-anchor=\"middle\" font-size=\"12\" fill=\"{MUTED}\">frame time (ms)</text>\n",
            x = self.left + PLOT_WIDTH / 2.0,
            y = bottom + 33.0,
        )
    }

    /// Where a baseline's line is named, right of its top.
    fn baseline_place(&self, time_ms: f64) -> Placed {
        Placed { x: self.at(time_ms, 1.0).0 + 3.0, y: TOP + 11.0, anchor: "start" }
    }

    /// The box of a baseline's name, kept clear of the points' labels.
    fn baseline_name(&self, time_ms: f64, label: &str) -> Rect {
        text_box(self.baseline_place(time_ms), format!("{label} frame").chars().count())
    }

    /// A baseline's frame time as a dashed vertical line, named at its top.
    fn baseline(&self, time_ms: f64, label: &str) -> String {
        let (x, _) = self.at(time_ms, 1.0);
        let place = self.baseline_place(time_ms);
        format!(
            "<line class=\"baseline\" x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{y2}\" stroke=\"{MUTED}\" \
             stroke-dasharray=\"4 3\"><title>{name} frame: {ms}</title></line>\
             <text x=\"{tx:.1}\" y=\"{ty}\" font-size=\"10\" fill=\"{MUTED}\">{name} frame</text>\n",
            name = escape(label),
            ms = milliseconds(time_ms),
            y2 = TOP + PLOT_HEIGHT,
            tx = place.x,
            ty = place.y,
        )
    }
}

/// A thin line from a point to its label where crowding moved the label away from it.
fn leader((x, y): (f64, f64), label: Rect) -> String {
    let (lx, ly) = (x.clamp(label.x0, label.x1), y.clamp(label.y0, label.y1));
    let distance = (lx - x).hypot(ly - y);
    if distance <= RADIUS + LEADER_FROM {
        return String::new();
    }
    let (x1, y1) = (x + (lx - x) * RADIUS / distance, y + (ly - y) * RADIUS / distance);
    format!("<line class=\"leader\" x1=\"{x1:.1}\" y1=\"{y1:.1}\" x2=\"{lx:.1}\" y2=\"{ly:.1}\" stroke=\"#7d8595\" stroke-width=\"1\"/>\n")
}

/// A point in its entry's table colour, ringed on the front, its numbers in its tooltip.
fn point_svg(p: &ErrorTimePoint, panel: &Panel, (x, y): (f64, f64)) -> String {
    let on_front = (panel.on_front)(p);
    let (stroke, stroke_width) = if on_front { (INK, 2.0) } else { ("#ffffff", 1.0) };
    format!(
        "<circle class=\"point{front_class}\" data-entry=\"{entry}\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{RADIUS}\" \
         fill=\"{colour}\" stroke=\"{stroke}\" stroke-width=\"{stroke_width}\"><title>{name}: {ms}, {metric} {value}{front}</title></circle>\n",
        front_class = if on_front { " pareto" } else { "" },
        entry = p.entry,
        colour = PALETTE[p.entry % PALETTE.len()],
        name = escape(&p.label),
        ms = milliseconds(p.frame_ms),
        metric = panel.metric,
        value = fixed4((panel.error)(p)),
        front = if on_front { " (on the Pareto front)" } else { "" },
    )
}

fn grid_ink(decade: bool) -> &'static str {
    if decade { "#d3d8e0" } else { "#eceef2" }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(entry: usize, label: &str, frame_ms: f64, rmse: f64, front: bool) -> ErrorTimePoint {
        ErrorTimePoint {
            entry,
            label: label.into(),
            technique: label.split_whitespace().next().unwrap().into(),
            frame_ms,
            visibility_rmse: rmse,
            flip_mean: rmse / 2.0,
            pareto_rmse: front,
            pareto_flip: front,
        }
    }

    #[test]
    fn labels_leave_out_the_words_every_point_shares() {
        let sweep = [point(0, "shadow_map filter=pcf taps=4", 1.0, 0.1, true), point(1, "shadow_map filter=pcf taps=9", 2.0, 0.05, true)];
        let (labels, common) = point_labels(&sweep);
        assert_eq!((labels, common), (vec!["taps=4".to_string(), "taps=9".to_string()], vec!["shadow_map", "filter=pcf"]));
        // A label of shared words only, or a single point, keeps every word.
        let mixed = [point(0, "shadow_map", 1.0, 0.1, true), point(1, "shadow_map size=512", 2.0, 0.05, true)];
        assert_eq!(point_labels(&mixed).0, ["shadow_map", "shadow_map size=512"]);
        assert_eq!(point_labels(&sweep[..1]).0, ["shadow_map filter=pcf taps=4"]);
    }

    #[test]
    fn long_labels_keep_their_technique_and_their_swept_value() {
        let short = shorten("multi_point base=shadow_volume pattern=halton samples=64");
        assert_eq!(short.chars().count(), LABEL_CHARS);
        assert!(short.starts_with("multi_point") && short.ends_with("samples=64") && short.contains('…'), "{short}");
        assert_eq!(shorten("shadow_map"), "shadow_map");
    }

    #[test]
    fn the_front_is_a_staircase_in_time_order() {
        assert_eq!(step_line(vec![(30.0, 10.0), (10.0, 50.0)]), step_line(vec![(10.0, 50.0), (30.0, 10.0)]));
        assert!(step_line(vec![(10.0, 50.0), (30.0, 10.0)]).contains("d=\"M 10.0 50.0 H 30.0 V 10.0\""));
        assert!(step_line(Vec::new()).is_empty());
    }

    #[test]
    fn labels_moved_away_from_their_point_get_a_leader_line() {
        let beside = Rect { x0: 108.0, y0: 95.0, x1: 180.0, y1: 107.0 };
        assert!(leader((100.0, 100.0), beside).is_empty());
        let away = Rect { x0: 108.0, y0: 70.0, x1: 180.0, y1: 82.0 };
        assert!(leader((100.0, 100.0), away).contains("x2=\"108.0\" y2=\"82.0\""), "{}", leader((100.0, 100.0), away));
    }

    #[test]
    fn zero_errors_sit_on_the_floor_and_the_caption_says_so() {
        let points = vec![point(0, "shadow_volume", 4.0, 0.0, true), point(2, "shadow_map", 1.0, 0.2, true)];
        let figure = error_time_figure(&ErrorVsTime { points, baselines: Vec::new() }, &SHADOWS);
        assert_eq!(figure.matches("<circle class=\"point").count(), 4, "one point per entry and panel");
        assert!(figure.contains("drawn at 10<sup>−4</sup>") && !figure.contains("NaN") && !figure.contains("inf"), "{figure}");
        // The floor is the error axis's lowest decade, at the bottom of the plot (inset).
        assert!(figure.contains(&format!("cy=\"{:.1}\"", TOP + PLOT_HEIGHT - INSET)), "{figure}");
        assert!(figure.contains(PALETTE[2]), "colours follow the entry, not the point's position");
    }
}
