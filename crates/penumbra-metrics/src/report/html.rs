//! `report.html`: one static page that works offline: inline CSS, an inline SVG chart, images
//! by relative path in the same directory, and no external fonts or scripts.

use super::chart::{Panel, summary_chart};
use super::error_time::ErrorVsTime;
use super::scatter::error_time_figure;
use super::{Comparison, Param, TechniqueEntry, Timings};
use crate::colormap::{diverging, magma};

const CSS: &str = include_str!("report.css");

/// Counts the images that loaded into `data-images-loaded` (of `data-images-total`) on
/// `<body>` and outlines broken ones, so a missing file shows, to a reader and to a test. On
/// every chart (`svg[data-chart]`) it writes the laid-out size, `data-rendered-size="WxH"`, and
/// `data-points-drawn`, the points (`circle.point`) laid out with a size inside it, so a test
/// sees what the browser drew.
const ONLOAD_SCRIPT: &str = r#"<script>
window.addEventListener("load", function () {
  var images = Array.prototype.slice.call(document.images);
  var loaded = images.filter(function (i) { return i.complete && i.naturalWidth > 0; });
  images.forEach(function (i) { if (loaded.indexOf(i) < 0) { i.classList.add("broken"); } });
  document.body.setAttribute("data-images-loaded", String(loaded.length));
  document.body.setAttribute("data-images-total", String(images.length));
  Array.prototype.forEach.call(document.querySelectorAll("svg[data-chart]"), function (svg) {
    var box = svg.getBoundingClientRect();
    var drawn = Array.prototype.filter.call(svg.querySelectorAll("circle.point"), function (c) {
      var r = c.getBoundingClientRect(), x = r.left + r.width / 2, y = r.top + r.height / 2;
      return r.width > 0 && x >= box.left && x <= box.right && y >= box.top && y <= box.bottom;
    });
    svg.setAttribute("data-rendered-size", Math.round(box.width) + "x" + Math.round(box.height));
    svg.setAttribute("data-points-drawn", String(drawn.length));
  });
});
</script>"#;

/// Categorical colours (Tableau 10), one per technique in the table and the chart.
pub(super) const PALETTE: [&str; 10] =
    ["#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"];

/// Largest displayed image width [CSS px]; smaller images are scaled up by whole factors.
const THUMB_WIDTH: u32 = 300;

/// The whole page for `comparison` (every input string HTML-escaped).
pub fn report_html(comparison: &Comparison) -> String {
    let c = comparison;
    let lights = c.reference.images.visibility.len();
    let mut page = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{scene} · penumbra compare</title>\n<style>\n{CSS}</style>\n</head>\n\
         <body data-images-loaded=\"0\" data-images-total=\"0\">\n<header>\n\
         <h1>{scene}<span class=\"sub\">penumbra compare</span></h1>\n\
         <p class=\"meta\">{w} × {h} px · {lights} light{s} · {device} · exposure {exposure} · \
         {n} technique{ns} against <b>{reference}</b></p>\n</header>\n<main>\n",
        scene = escape(&c.scene),
        w = c.width,
        h = c.height,
        s = if lights == 1 { "" } else { "s" },
        device = escape(&c.device),
        exposure = c.options.exposure,
        n = c.techniques.len(),
        ns = if c.techniques.len() == 1 { "" } else { "s" },
        reference = escape(&c.reference.name),
    );
    page += &summary(c);
    page += &reference_section(c);
    for (i, t) in c.techniques.iter().enumerate() {
        page += &technique_section(c, i, t);
    }
    if let Some(ao) = &c.ambient_occlusion {
        page += &ambient_occlusion_section(c, ao);
    }
    page += &footer(c);
    page += "</main>\n";
    page += ONLOAD_SCRIPT;
    page += "\n</body>\n</html>\n";
    page
}

/// A summary column: lower is better unless `higher_is_better`.
struct Column {
    head: &'static str,
    tip: &'static str,
    /// Headline columns are named in the verdict line and drawn in the chart:
    /// (verdict label, chart title as SVG markup).
    headline: Option<(&'static str, &'static str)>,
    value: fn(&TechniqueEntry) -> f64,
    format: fn(f64) -> String,
    higher_is_better: bool,
}

const COLUMNS: [Column; 9] = [
    Column {
        head: "misclassified",
        tip: "pixels with |ΔS| > 0.5, all lights",
        headline: Some(("Fewest misclassified", "misclassified")),
        value: |t| t.metrics.visibility.all_lights.misclassified_fraction,
        format: percent,
        higher_is_better: false,
    },
    Column {
        head: "near boundary",
        tip: "misclassified among pixels near a reference shadow boundary",
        headline: None,
        value: |t| t.metrics.visibility.all_lights.boundary_misclassified_fraction,
        format: percent,
        higher_is_better: false,
    },
    Column {
        head: "false lit",
        tip: "pixels with ΔS > 0.5 (light leaks)",
        headline: None,
        value: |t| t.metrics.visibility.all_lights.false_lit as f64,
        format: count,
        higher_is_better: false,
    },
    Column {
        head: "false shadowed",
        tip: "pixels with ΔS < −0.5 (acne, over-darkening)",
        headline: None,
        value: |t| t.metrics.visibility.all_lights.false_shadowed as f64,
        format: count,
        higher_is_better: false,
    },
    Column {
        head: "S<sub>l</sub> MAE",
        tip: "mean |ΔS|",
        headline: None,
        value: |t| t.metrics.visibility.all_lights.mae,
        format: fixed4,
        higher_is_better: false,
    },
    Column {
        head: "S<sub>l</sub> RMSE",
        tip: "root mean square ΔS",
        headline: Some(("lowest S<sub>l</sub> RMSE", "S<tspan baseline-shift=\"sub\" font-size=\"10\">l</tspan> RMSE")),
        value: |t| t.metrics.visibility.all_lights.rmse,
        format: fixed4,
        higher_is_better: false,
    },
    Column {
        head: "mean FLIP",
        tip: "LDR-FLIP of the tone-mapped images, 0 = indistinguishable",
        headline: Some(("lowest FLIP", "mean FLIP")),
        value: |t| t.metrics.image.flip_mean,
        format: fixed4,
        higher_is_better: false,
    },
    Column {
        head: "PSNR sRGB",
        tip: "PSNR of the 8-bit sRGB images",
        headline: None,
        value: |t| t.metrics.image.psnr_srgb8_db.unwrap_or(f64::INFINITY),
        format: decibels,
        higher_is_better: true,
    },
    Column {
        head: "total time",
        tip: "sum of the technique's timed passes",
        headline: Some(("fastest", "total time")),
        value: |t| t.timings.total_ms(),
        format: milliseconds,
        higher_is_better: false,
    },
];

/// The entries a column ranks: not the baselines (`none` is trivially fastest and never
/// falsely shadowed).
fn ranked(techniques: &[TechniqueEntry]) -> Vec<&TechniqueEntry> {
    techniques.iter().filter(|t| !t.baseline).collect()
}

/// The best value of a column over the ranked techniques, as the report prints it (so that
/// values that print alike tie), or `None` with fewer than two to rank or nothing to measure.
fn best(c: &Comparison, column: &Column) -> Option<String> {
    let ranked = ranked(&c.techniques);
    if ranked.len() < 2 || c.nothing_to_measure.is_some() {
        return None;
    }
    let values = ranked.iter().map(|t| (column.value)(t));
    let best = if column.higher_is_better { values.reduce(f64::max) } else { values.reduce(f64::min) };
    best.map(column.format)
}

/// Whether `t` holds the best value of `column` (ties included).
fn is_best(t: &TechniqueEntry, column: &Column, best: &Option<String>) -> bool {
    !t.baseline && best.as_deref() == Some((column.format)((column.value)(t)).as_str())
}

fn summary(c: &Comparison) -> String {
    let mut s = String::from("<section id=\"summary\">\n<h2>Summary</h2>\n");
    s += &verdict(c);
    s += "<table class=\"summary\">\n<thead><tr><th>technique</th><th class=\"params\">parameters</th>";
    for col in &COLUMNS {
        s += &format!("<th title=\"{}\">{}</th>", escape(col.tip), col.head);
    }
    s += "</tr></thead>\n<tbody>\n";
    let bests: Vec<Option<String>> = COLUMNS.iter().map(|col| best(c, col)).collect();
    for (i, t) in c.techniques.iter().enumerate() {
        s += &format!(
            "<tr class=\"summary-row\" data-technique=\"{name}\">\
             <td class=\"name\">{swatch}<a href=\"#technique-{i}\">{label}</a></td><td class=\"params\">{params}</td>",
            name = escape(&t.name),
            label = escape(&t.label),
            swatch = swatch(i),
            params = params_inline(&t.params, t.materials.as_deref()),
        );
        for (col, best) in COLUMNS.iter().zip(&bests) {
            let class = if is_best(t, col, best) { " class=\"best\"" } else { "" };
            s += &format!("<td{class}>{}</td>", (col.format)((col.value)(t)));
        }
        s += "</tr>\n";
    }
    s += "</tbody>\n</table>\n";
    if !c.techniques.is_empty() {
        s += &format!(
            "<figure class=\"chart\">\n{}<figcaption>Lower is better in every panel; the best value is in green \
             (baselines, which cast no shadows, are not ranked).</figcaption>\n</figure>\n",
            chart(&c.techniques)
        );
    }
    // The front names winners, so like the verdict it is not drawn when there is nothing to measure.
    if c.nothing_to_measure.is_none() {
        s += &error_time_figure(&ErrorVsTime::new(&c.techniques), &super::scatter::SHADOWS);
    }
    s += "</section>\n";
    s
}

/// The headline columns as bar panels.
fn chart(techniques: &[TechniqueEntry]) -> String {
    let names: Vec<String> = techniques.iter().map(|t| t.label.clone()).collect();
    let panels: Vec<Panel> = COLUMNS
        .iter()
        .filter_map(|col| {
            let (_, title) = col.headline?;
            let values: Vec<f64> = techniques.iter().map(col.value).collect();
            let labels = values.iter().map(|&v| (col.format)(v)).collect();
            Some(Panel { title, values, labels })
        })
        .collect();
    summary_chart(&names, &panels)
}

/// One line naming the best technique (all of them on a tie, as printed) of every headline
/// column, among the ranked (non-baseline) techniques; or why nothing is ranked.
fn verdict(c: &Comparison) -> String {
    if let Some(why) = &c.nothing_to_measure {
        return format!("<p class=\"verdict\">Nothing to measure: {}. No technique is ranked.</p>\n", escape(why));
    }
    let parts: Vec<String> = COLUMNS
        .iter()
        .filter_map(|col| {
            let (what, _) = col.headline?;
            let best = best(c, col)?;
            let names: Vec<String> =
                c.techniques.iter().filter(|t| is_best(t, col, &Some(best.clone()))).map(|t| format!("<b>{}</b>", escape(&t.label))).collect();
            Some(format!("{what}: {} ({best})", names.join(", ")))
        })
        .collect();
    match (c.techniques.len(), parts.is_empty()) {
        (0, _) => "<p class=\"verdict\">No techniques were compared.</p>\n".into(),
        (_, true) => "<p class=\"verdict\">Fewer than two techniques besides the baselines; nothing to rank.</p>\n".into(),
        _ => format!("<p class=\"verdict\">{}.</p>\n", parts.join(" · ")),
    }
}

fn reference_section(c: &Comparison) -> String {
    let r = &c.reference;
    let mut s = format!("<section class=\"entry\" id=\"reference\">\n<h2>Reference: {}</h2>\n", escape(&r.name));
    s += &params_line(&r.params, r.materials.as_deref());
    s += "<div class=\"gallery\">\n";
    s += &figure(&r.images.image, &format!("radiance × {}", c.options.exposure), c);
    for (l, file) in r.images.visibility.iter().enumerate() {
        s += &figure(file, &format!("S<sub>l</sub>, light {l}"), c);
    }
    s += "</div>\n<div class=\"tables\">\n";
    s += &timings_table(&r.timings);
    s += "</div>\n</section>\n";
    s
}

fn technique_section(c: &Comparison, i: usize, t: &TechniqueEntry) -> String {
    let name = escape(&t.label);
    let mut s = format!("<section class=\"entry\" id=\"technique-{i}\">\n<h2>{}{name}</h2>\n", swatch(i));
    s += &params_line(&t.params, t.materials.as_deref());
    s += &format!(
        "<div class=\"gallery\">\n<div class=\"col-head\">reference</div><div class=\"col-head\">{name}</div>\
         <div class=\"col-head\">error against the reference</div>\n"
    );
    let exposure = c.options.exposure;
    s += &figure(&c.reference.images.image, &format!("radiance × {exposure}"), c);
    s += &figure(&t.images.image, &format!("radiance × {exposure}"), c);
    let flip_caption = format!("FLIP, mean {}", fixed4(t.metrics.image.flip_mean));
    s += &figure_with_legend(&t.images.flip, &flip_caption, &legend(magma, 0.0, "0", "1"), c);
    let per_light = t.images.visibility.iter().zip(&t.images.difference).zip(&c.reference.images.visibility);
    for (l, ((vis, diff), ref_vis)) in per_light.enumerate() {
        s += &figure(ref_vis, &format!("S<sub>l</sub>, light {l}"), c);
        s += &figure(vis, &format!("S<sub>l</sub>, light {l}"), c);
        let caption = format!("ΔS = technique − reference, light {l}");
        let ramp = legend(diverging, -1.0, "−1 false-shadowed", "+1 false-lit");
        s += &figure_with_legend(diff, &caption, &format!("{ramp}{}", no_surface_swatch()), c);
    }
    s += "</div>\n<div class=\"tables\">\n";
    s += &visibility_table(t);
    s += &image_table(t);
    s += &timings_table(&t.timings);
    s += "</div>\n</section>\n";
    s
}

/// The ambient-occlusion methods (`compare --ao`): their table, their error-versus-time chart,
/// and each one's AO beside the truth at its radius with the signed difference.
fn ambient_occlusion_section(c: &Comparison, ao: &crate::AoComparison) -> String {
    let radius = |r: Option<f64>| r.map_or("unbounded".to_string(), |r| format!("{r} m"));
    let mut s = String::from(
        "<section class=\"entry\" id=\"ambient-occlusion\">\n<h2>Ambient occlusion</h2>\n\
         <p class=\"params-line\">AO, the cosine-weighted fraction of the ambient sky each surface point sees, of \
         each method against the reference's at the same radius (occluders farther away do not count), over the \
         surface pixels; the frame is technique <code>none</code>'s with the method.</p>\n\
         <table class=\"summary\" id=\"ao-summary\">\n<thead><tr><th>method</th><th class=\"params\">parameters</th>\
         <th>radius</th><th title=\"mean |ΔAO|\">AO MAE</th><th title=\"root mean square ΔAO\">AO RMSE</th>\
         <th title=\"mean ΔAO: below 0 too occluded\">bias</th><th>AO passes</th><th>frame</th></tr></thead>\n<tbody>\n",
    );
    let best_rmse = fixed4(ao.methods.iter().map(|m| m.metrics.rmse).fold(f64::INFINITY, f64::min));
    for (i, m) in ao.methods.iter().enumerate() {
        let best = if fixed4(m.metrics.rmse) == best_rmse { " class=\"best\"" } else { "" };
        s += &format!(
            "<tr class=\"ao-row\" data-method=\"{name}\"><td class=\"name\">{swatch}<a href=\"#ao-{i}\">{label}</a></td>\
             <td class=\"params\">{params}</td><td>{radius}</td><td>{mae}</td><td{best}>{rmse}</td><td>{bias:+.4}</td><td>{ao_ms}</td><td>{frame}</td></tr>\n",
            name = escape(&m.name),
            label = escape(&m.label),
            swatch = swatch(i),
            params = params_inline(&m.params, None),
            radius = radius(m.radius),
            mae = fixed4(m.metrics.mae),
            rmse = fixed4(m.metrics.rmse),
            bias = m.metrics.bias,
            ao_ms = milliseconds(m.ao_ms),
            frame = milliseconds(m.timings.total_ms()),
        );
    }
    s += &format!("</tbody>\n</table>\n<p class=\"params-line\">The frame without ambient occlusion: {}.</p>\n", milliseconds(ao.baseline_frame_ms));
    s += &error_time_figure(&ErrorVsTime::for_ambient_occlusion(ao), &super::scatter::AMBIENT_OCCLUSION);
    for (i, m) in ao.methods.iter().enumerate() {
        let truth = &ao.references[m.reference];
        s += &format!("<h3 id=\"ao-{i}\">{}{}</h3>\n<div class=\"gallery\">\n", swatch(i), escape(&m.label));
        s += &figure(&truth.image, &format!("reference AO, radius {}", radius(truth.radius)), c);
        s += &figure(&m.images.ao, &format!("AO, RMSE {}", fixed4(m.metrics.rmse)), c);
        let ramp = legend(diverging, -1.0, "−1 too occluded", "+1 too open");
        s += &figure_with_legend(&m.images.difference, "ΔAO = method − reference", &format!("{ramp}{}", no_surface_swatch()), c);
        s += "</div>\n<div class=\"tables\">\n";
        s += &timings_table(&m.timings);
        s += "</div>\n";
    }
    s + "</section>\n"
}

fn visibility_table(t: &TechniqueEntry) -> String {
    let mut s = String::from(
        "<table class=\"visibility\">\n<caption><h3>S<sub>l</sub> against the reference</h3></caption>\n\
         <thead><tr><th>light</th><th>pixels</th><th>misclassified</th><th>near boundary</th>\
         <th>false lit</th><th>false shadowed</th><th>MAE</th><th>RMSE</th></tr></thead>\n<tbody>\n",
    );
    let v = &t.metrics.visibility;
    let rows = v.per_light.iter().enumerate().map(|(l, m)| (l.to_string(), m));
    for (label, m) in rows.chain(std::iter::once(("all".to_string(), &v.all_lights))) {
        s += &format!(
            "<tr><td>{label}</td><td>{}</td><td>{} <span class=\"source\">({})</span></td>\
             <td>{} <span class=\"source\">(of {})</span></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            m.pixels,
            percent(m.misclassified_fraction),
            m.misclassified,
            percent(m.boundary_misclassified_fraction),
            m.boundary_pixels,
            m.false_lit,
            m.false_shadowed,
            fixed4(m.mae),
            fixed4(m.rmse),
        );
    }
    s + "</tbody>\n</table>\n"
}

fn image_table(t: &TechniqueEntry) -> String {
    let m = &t.metrics.image;
    format!(
        "<table class=\"image\">\n<caption><h3>Image against the reference</h3></caption>\n<tbody>\n\
         <tr><td>mean FLIP</td><td>{}</td></tr>\n<tr><td>PSNR, 8-bit sRGB</td><td>{}</td></tr>\n\
         <tr><td>PSNR, linear (peak {} W/(m²·sr))</td><td>{}</td></tr>\n</tbody>\n</table>\n",
        fixed4(m.flip_mean),
        decibels(m.psnr_srgb8_db.unwrap_or(f64::INFINITY)),
        m.psnr_linear_peak,
        decibels(m.psnr_linear_db.unwrap_or(f64::INFINITY)),
    )
}

fn timings_table(timings: &Timings) -> String {
    let mut s = String::from(
        "<table class=\"timings\">\n<caption><h3>Passes</h3></caption>\n\
         <thead><tr><th>pass</th><th>time</th><th></th><th>source</th></tr></thead>\n<tbody>\n",
    );
    let longest = timings.passes().iter().map(|p| p.milliseconds).fold(0.0, f64::max);
    for p in timings.passes() {
        let width = if longest > 0.0 { (120.0 * p.milliseconds / longest).round().max(1.0) } else { 1.0 };
        let source = match p.source {
            super::TimingSource::GpuTimestamps => "GPU timestamps",
            super::TimingSource::WallClock => "wall clock",
        };
        s += &format!(
            "<tr><td><code>{}</code></td><td>{}</td>\
             <td class=\"bar-cell\"><span class=\"bar\" style=\"width:{width}px\"></span></td>\
             <td class=\"source\">{source}</td></tr>\n",
            escape(&p.label),
            milliseconds(p.milliseconds),
        );
    }
    s += &format!(
        "<tr><td><b>total</b></td><td><b>{}</b></td><td></td><td></td></tr>\n",
        milliseconds(timings.total_ms())
    );
    s + "</tbody>\n</table>\n"
}

fn footer(c: &Comparison) -> String {
    format!(
        "<footer>\n<dl>\n\
         <dt>ΔS, misclassified</dt><dd>ΔS = S<sub>l</sub>(technique) − S<sub>l</sub>(reference) per light and \
         foreground pixel (background pixels are excluded everywhere). Misclassified: |ΔS| &gt; 0.5; false lit: \
         ΔS &gt; 0.5; false shadowed: ΔS &lt; −0.5. “all” pools every (pixel, light) pair.</dd>\n\
         <dt>Near boundary</dt><dd>Foreground pixels within {k} px (a {side}×{side} square) of a reference pixel that \
         differs by more than 0.5 from a neighbour, or whose reference S lies strictly between 0.05 and 0.95.</dd>\n\
         <dt>FLIP</dt><dd>LDR-FLIP (Andersson et al. 2020) of the tone-mapped sRGB images at {ppd} pixels per \
         degree, averaged over foreground pixels; magma heat map, black = no perceived difference.</dd>\n\
         <dt>PSNR</dt><dd>On 8-bit sRGB (peak 255) and on linear radiance (peak 1 / exposure, the radiance that \
         maps to white); ∞ for identical images.</dd>\n\
         <dt>Times</dt><dd>Per labelled pass, from GPU timestamp queries or the wall clock as marked; the total is \
         their sum.</dd>\n</dl>\n</footer>\n",
        k = c.options.boundary_radius,
        side = 2 * c.options.boundary_radius + 1,
        ppd = c.options.pixels_per_degree,
    )
}

fn swatch(i: usize) -> String {
    format!("<span class=\"swatch\" style=\"background:{}\"></span>", PALETTE[i % PALETTE.len()])
}

/// The parameters the user set, then (greyed) the defaults that apply to the scene, then what
/// the technique makes of the scene's cut-outs and translucent casters (`materials`), when it
/// has any.
fn params_inline(params: &[Param], materials: Option<&str>) -> String {
    let code = |p: &Param| format!("<code>{}={}</code>", escape(&p.key), escape(&p.value));
    let set: Vec<String> = params.iter().filter(|p| p.set).map(code).collect();
    let defaults: Vec<String> = params.iter().filter(|p| !p.set).map(code).collect();
    let mut parts = Vec::new();
    if !set.is_empty() {
        parts.push(set.join(" "));
    }
    if !defaults.is_empty() {
        parts.push(format!("<span class=\"defaults\">defaults: {}</span>", defaults.join(" ")));
    }
    if parts.is_empty() {
        parts.push("<span class=\"source\">no parameters</span>".into());
    }
    if let Some(materials) = materials {
        parts.push(format!("<span class=\"materials\">{}</span>", escape(materials)));
    }
    parts.join(" ")
}

fn params_line(params: &[Param], materials: Option<&str>) -> String {
    format!("<p class=\"params-line\">{}</p>\n", params_inline(params, materials))
}

/// An image linked to its full-size file; `caption` is trusted markup made here.
fn figure(file: &str, caption: &str, c: &Comparison) -> String {
    figure_with_legend(file, caption, "", c)
}

fn figure_with_legend(file: &str, caption: &str, legend: &str, c: &Comparison) -> String {
    let (w, h, class) = display_size(c.width, c.height);
    let src = url(file);
    format!(
        "<figure><a href=\"{src}\"><img src=\"{src}\" width=\"{w}\" height=\"{h}\"{class} alt=\"{alt}\"></a>\
         <figcaption>{caption}</figcaption>{legend}</figure>\n",
        alt = escape(file),
    )
}

/// Display size: at most [`THUMB_WIDTH`] wide; small images grow by a whole factor, pixelated.
fn display_size(width: u32, height: u32) -> (u32, u32, &'static str) {
    let width = width.max(1);
    if width >= THUMB_WIDTH {
        let h = (u64::from(height) * u64::from(THUMB_WIDTH) / u64::from(width)).max(1) as u32;
        (THUMB_WIDTH, h, "")
    } else {
        let k = THUMB_WIDTH / width;
        (width * k, height * k, if k > 1 { " class=\"pixelated\"" } else { "" })
    }
}

/// A colour ramp sampled from the colormap itself, so the legend cannot drift from the PNGs.
fn legend(map: fn(f32) -> [u8; 3], from: f32, low: &str, high: &str) -> String {
    let stops: Vec<String> = (0..=8)
        .map(|k| {
            let f = k as f32 / 8.0;
            let [r, g, b] = map(from + (1.0 - from) * f);
            format!("rgb({r},{g},{b}) {}%", (f * 100.0).round())
        })
        .collect();
    format!(
        "<div class=\"legend\"><span>{low}</span>\
         <span class=\"ramp\" style=\"background:linear-gradient(to right,{})\"></span><span>{high}</span></div>",
        stops.join(",")
    )
}

/// The legend entry of the error maps' background colour (pixels without a surface, which
/// ΔS does not measure), taken from the same constant the maps are drawn with.
fn no_surface_swatch() -> String {
    let [r, g, b] = crate::png::UNMEASURED_GREY;
    format!("<div class=\"legend\"><span class=\"swatch\" style=\"background:rgb({r},{g},{b})\"></span><span>no surface</span></div>")
}

/// A file name as a relative URL: percent-encoded outside RFC 3986's unreserved characters.
fn url(file: &str) -> String {
    file.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => (b as char).to_string(),
            _ => format!("%{b:02X}"),
        })
        .collect()
}

/// Escapes text for HTML content and quoted attributes.
pub(super) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(ch),
        }
    }
    out
}

pub(super) fn percent(fraction: f64) -> String {
    let p = 100.0 * fraction;
    if p == 0.0 {
        "0 %".into()
    } else if p < 0.1 {
        format!("{p:.3} %")
    } else {
        format!("{p:.2} %")
    }
}

pub(super) fn fixed4(v: f64) -> String {
    format!("{v:.4}")
}

fn count(v: f64) -> String {
    format!("{v}")
}

fn decibels(db: f64) -> String {
    if db.is_infinite() { "∞".into() } else { format!("{db:.1} dB") }
}

pub(super) fn milliseconds(ms: f64) -> String {
    if ms < 0.1 { format!("{ms:.3} ms") } else { format!("{ms:.2} ms") }
}
