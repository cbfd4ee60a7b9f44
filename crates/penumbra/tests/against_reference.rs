//! Every technique against the reference tracer (points=gbuffer), row by row of one table,
//! tests/reference_bounds.txt: scene × size × seed × technique × variant × mask × lights ×
//! metric × bound. A technique adds rows there, not a test here.
//!
//! Each (scene, size, seed) gets one renderer, on which the reference (once per set of its own
//! parameters) and `none` (when a `lit` mask needs it) are rendered once for all of its rows.
//! One test per technique, so that the techniques run on parallel threads and a failure names
//! its technique; each lists every row over its bound.

mod common;

use penumbra::frame::Terminator;
use common::{Frame, scenes};
use penumbra::{FrameImages, Params, Renderer, TechniqueDesc};
use penumbra_gpu::GpuContext;
use penumbra_scene::Scene;
use std::fmt::Display;
use std::str::FromStr;

const TABLE: &str = include_str!("reference_bounds.txt");
const TABLE_NAME: &str = "reference_bounds.txt";

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mask {
    Foreground,
    Lit,
    PlanarReceivers,
}

const MASKS: &[(&str, Mask)] = &[("foreground", Mask::Foreground), ("lit", Mask::Lit), ("planar_receivers", Mask::PlanarReceivers)];

#[derive(Clone, Copy, Debug, PartialEq)]
enum Lights {
    One(usize),
    Worst,
    Each,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Metric {
    Misclassified,
    /// |S − S_ref| > 0.05: the issue-25 bound of exact techniques, where S_l takes the values
    /// between 0 and 1 that translucent casters give (a misclassification misses those).
    OffBy005,
    /// The root mean square of S − S_ref: the soft techniques' measure (issue 29), where a
    /// penumbra's every shade counts and a misclassification counts only past one half.
    Rmse,
}

const METRICS: &[(&str, Metric)] = &[("misclassified", Metric::Misclassified), ("off_by_0.05", Metric::OffBy005), ("rmse", Metric::Rmse)];

/// The value of `text` in a table of words.
fn lookup<T: Copy>(words: &[(&str, T)], what: &str, text: &str) -> Result<T, String> {
    match words.iter().find(|(w, _)| *w == text) {
        Some(&(_, value)) => Ok(value),
        None => Err(format!("{what} '{text}' is not one of {}", words.iter().map(|(w, _)| *w).collect::<Vec<_>>().join(", "))),
    }
}

/// The word of `value` in a table of words.
fn word<T: PartialEq>(words: &[(&'static str, T)], value: T) -> &'static str {
    words.iter().find(|(_, v)| *v == value).expect("every value has a word").0
}

/// What the reference must show on the mask, per light checked, for a row to prove anything
/// (strict lower bounds on pixel counts).
#[derive(Clone, Copy, Debug, Default)]
struct Needs {
    pixels: usize,
    shadowed: usize,
}

/// One row of the table.
struct Row {
    line: usize,
    scene: String,
    frame: Frame,
    technique: &'static TechniqueDesc,
    sets: Vec<(String, String)>,
    params: Params,
    /// The reference's parameters, sorted by key so that equal sets share one render.
    reference_sets: Vec<(String, String)>,
    reference_params: Params,
    mask: Mask,
    lights: Lights,
    metric: Metric,
    bound: f64,
    needs: Needs,
}

impl Row {
    fn describe(&self) -> String {
        let words = |sets: &[(String, String)]| sets.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ");
        let reference = if self.reference_sets.is_empty() { String::new() } else { format!(" vs reference [{}]", words(&self.reference_sets)) };
        format!(
            "line {} {} {}x{} seed {} {} [{}]{reference}",
            self.line,
            self.scene,
            self.frame.width,
            self.frame.height,
            self.frame.seed,
            self.technique.name,
            words(&self.sets)
        )
    }
}

/// The rows of `text`; a malformed row panics with its line number.
fn parse(text: &str, source: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        rows.push(parse_row(line, i + 1).unwrap_or_else(|e| panic!("{source} line {}: {e}\n  {line}", i + 1)));
    }
    rows
}

fn parse_row(text: &str, line: usize) -> Result<Row, String> {
    let cells: Vec<&str> = text.split('|').map(str::trim).collect();
    let [scene, size, seed, technique, sets, reference_sets, mask, lights, metric, bound, needs, why] = cells[..] else {
        return Err(format!("{} columns, not 12 (scene | size | seed | technique | sets | reference | mask | lights | metric | bound | needs | why)", cells.len()));
    };
    if !scenes::exists(scene) {
        return Err(format!("no test scene '{scene}'; known: {}", scenes::names().join(", ")));
    }
    // WxH, and optionally the frame's terminator: `256x256 raw` decides shadows at the flat
    // triangles (the default is the CLI's, offset).
    let (dimensions, terminator) = match size.split_whitespace().collect::<Vec<_>>()[..] {
        [d] => (d, Terminator::Offset),
        [d, "raw"] => (d, Terminator::Raw),
        [d, "offset"] => (d, Terminator::Offset),
        _ => return Err(format!("size '{size}' is not WxH, WxH raw or WxH offset")),
    };
    let (width, height) = dimensions.split_once('x').ok_or_else(|| format!("size '{size}' is not WxH"))?;
    let frame = Frame { width: number("width", width)?, height: number("height", height)?, seed: number("seed", seed)?, terminator };
    let technique = penumbra::registry::find(technique).map_err(|e| e.to_string())?;
    let sets = assignments(sets)?;
    let params = technique.parse(&sets).map_err(|e| e.to_string())?;
    let mut reference_sets = assignments(reference_sets)?;
    reference_sets.sort();
    let reference_params = penumbra::registry::find("reference").unwrap().parse(&reference_sets).map_err(|e| e.to_string())?;
    let mask = lookup(MASKS, "mask", mask)?;
    let lights = match lights {
        "worst" => Lights::Worst,
        "each" => Lights::Each,
        _ => Lights::One(lights.parse().map_err(|_| format!("lights '{lights}' is not a light index, worst or each"))?),
    };
    let metric = lookup(METRICS, "metric", metric)?;
    let bound = bound.parse::<f64>().ok().filter(|b| b.is_finite() && *b >= 0.0).ok_or_else(|| format!("bound '{bound}' is not a number ≥ 0"))?;
    let mut parsed_needs = Needs::default();
    for word in needs.split_whitespace() {
        let (what, count) = word.split_once('>').ok_or_else(|| format!("needs '{word}' is not pixels>N or shadowed>N"))?;
        let count = count.parse().map_err(|_| format!("needs '{word}': '{count}' is not a count"))?;
        match what {
            "pixels" => parsed_needs.pixels = count,
            "shadowed" => parsed_needs.shadowed = count,
            _ => return Err(format!("needs '{word}' is not pixels>N or shadowed>N")),
        }
    }
    if why.is_empty() {
        return Err("the why column is empty: say why the bound is what it is".to_string());
    }
    Ok(Row {
        line,
        scene: scene.to_string(),
        frame,
        technique,
        sets,
        params,
        reference_sets,
        reference_params,
        mask,
        lights,
        metric,
        bound,
        needs: parsed_needs,
    })
}

fn number<T: FromStr<Err: Display>>(what: &str, text: &str) -> Result<T, String> {
    text.parse().map_err(|e| format!("{what} '{text}': {e}"))
}

fn assignments(words: &str) -> Result<Vec<(String, String)>, String> {
    words.split_whitespace().map(|w| penumbra::params::split_assignment(w).map_err(|e| e.to_string())).collect()
}

/// The renders one (scene, size, seed) group shares: the reference per parameter set, `none`
/// and the planar receivers' mask, each made for the first row that needs it.
struct Group<'a> {
    scene: &'a Scene,
    renderer: Renderer<'a>,
    references: Vec<(Params, FrameImages)>,
    none: Option<FrameImages>,
    planar_receivers: Option<Vec<bool>>,
}

impl<'a> Group<'a> {
    fn new(gpu: &'a GpuContext, scene: &'a Scene, frame: Frame) -> Group<'a> {
        Group { scene, renderer: common::renderer(gpu, scene, frame), references: Vec::new(), none: None, planar_receivers: None }
    }

    fn render(&self, desc: &'static TechniqueDesc, params: &Params) -> FrameImages {
        let mut technique = desc.build(params.clone(), &self.renderer).unwrap();
        let frame = self.renderer.render(&mut technique).unwrap();
        self.renderer.read_images(frame).unwrap()
    }

    /// Renders what `row` is compared with, unless an earlier row of the group did.
    fn prepare(&mut self, row: &Row) {
        if !self.references.iter().any(|(p, _)| *p == row.reference_params) {
            let images = self.render(penumbra::registry::find("reference").unwrap(), &row.reference_params);
            self.references.push((row.reference_params.clone(), images));
        }
        if row.mask == Mask::Lit && self.none.is_none() {
            let none = penumbra::registry::find("none").unwrap();
            self.none = Some(self.render(none, &none.parse(&[]).unwrap()));
        }
        if row.mask == Mask::PlanarReceivers && self.planar_receivers.is_none() {
            // Every render of the group draws the same G-buffer.
            let receivers = common::planar_receivers(self.scene, &self.references[0].1);
            self.planar_receivers = Some(receivers);
        }
    }

    /// The reference and the mask of a prepared row.
    fn reference_and_mask(&self, row: &Row) -> (&FrameImages, Vec<bool>) {
        let reference = &self.references.iter().find(|(p, _)| *p == row.reference_params).expect("prepared").1;
        let mask = match row.mask {
            Mask::Foreground => common::foreground(reference),
            Mask::Lit => common::lit(self.none.as_ref().expect("prepared")),
            Mask::PlanarReceivers => self.planar_receivers.clone().expect("prepared"),
        };
        (reference, mask)
    }
}

/// Measures one row: prints the metric of each light checked (or of the worst light) beside
/// the bound, and returns the failures.
fn measure(row: &Row, images: &FrameImages, reference: &FrameImages, mask: &[bool]) -> Vec<String> {
    let lights = reference.visibility.len();
    assert_eq!(images.visibility.len(), lights, "{}: one S_l per light", row.describe());
    let checked: Vec<usize> = match row.lights {
        Lights::One(l) => {
            assert!(l < lights, "{}: light {l} of a scene with {lights}", row.describe());
            vec![l]
        }
        Lights::Worst | Lights::Each => (0..lights).collect(),
    };
    let pixels = mask.iter().filter(|m| **m).count();
    let shadowed = |l: usize| (0..mask.len()).filter(|&i| mask[i] && reference.visibility[l][i] < 0.5).count();
    let mut failures = Vec::new();
    for &l in &checked {
        if pixels <= row.needs.pixels || shadowed(l) <= row.needs.shadowed {
            failures.push(format!(
                "{}, light {l}: the reference shows {pixels} mask pixels, {} shadowed; the row needs more than {} and {}",
                row.describe(),
                shadowed(l),
                row.needs.pixels,
                row.needs.shadowed
            ));
        }
    }
    let value = |l: usize| match row.metric {
        Metric::Misclassified => common::misclassified(&images.visibility[l], &reference.visibility[l], mask),
        Metric::OffBy005 => common::differing(&images.visibility[l], &reference.visibility[l], mask, 0.05),
        Metric::Rmse => common::rmse(&images.visibility[l], &reference.visibility[l], mask),
    };
    // Fractions of pixels print as percentages, an RMSE as itself.
    let shown = |v: f64| if row.metric == Metric::Rmse { format!("{v:.4}") } else { format!("{:.4} %", 100.0 * v) };
    let mut measured: Vec<(usize, f64)> = checked.iter().map(|&l| (l, value(l))).collect();
    if row.lights == Lights::Worst {
        // NaN (an empty mask) is the worst of all.
        let worst = measured.iter().copied().reduce(|a, b| if b.1.is_nan() || b.1 > a.1 { b } else { a }).unwrap();
        measured = vec![worst];
    }
    for (l, value) in measured {
        let what = format!("{}, light {l}{}", row.describe(), if row.lights == Lights::Worst { " (the worst)" } else { "" });
        eprintln!(
            "{what}: {} {} (bound {}) on {} ({pixels} pixels, {} shadowed in the reference)",
            word(METRICS, row.metric),
            shown(value),
            shown(row.bound),
            word(MASKS, row.mask),
            shadowed(l)
        );
        // `!(≤)` so that NaN fails.
        if !(value <= row.bound) {
            failures.push(format!("{what}: {} over {}", shown(value), shown(row.bound)));
        }
    }
    failures
}

/// Checks every row of `technique`, a group of rows at a time.
fn check(technique: &str) {
    let rows: Vec<Row> = parse(TABLE, TABLE_NAME).into_iter().filter(|r| r.technique.name == technique).collect();
    assert!(!rows.is_empty(), "{TABLE_NAME} has no rows for '{technique}'");
    let mut groups: Vec<(&str, Frame)> = Vec::new();
    for row in &rows {
        if !groups.contains(&(row.scene.as_str(), row.frame)) {
            groups.push((row.scene.as_str(), row.frame));
        }
    }
    let gpu = GpuContext::new().unwrap();
    let mut failures = Vec::new();
    for (name, frame) in groups {
        let scene = scenes::by_name(name).unwrap();
        let mut group = Group::new(&gpu, &scene, frame);
        for row in rows.iter().filter(|r| (r.scene.as_str(), r.frame) == (name, frame)) {
            let images = group.render(row.technique, &row.params);
            group.prepare(row);
            let (reference, mask) = group.reference_and_mask(row);
            failures.extend(measure(row, &images, reference, &mask));
        }
    }
    assert!(failures.is_empty(), "{} failures in the {} rows of '{technique}':\n{}", failures.len(), rows.len(), failures.join("\n"));
}

#[test]
fn planar_projection_within_bounds() {
    check("planar_projection");
}

#[test]
fn projective_texture_within_bounds() {
    check("projective_texture");
}

#[test]
fn shadow_volume_within_bounds() {
    check("shadow_volume");
}

#[test]
fn shadow_map_within_bounds() {
    check("shadow_map");
}

#[test]
fn penumbra_map_within_bounds() {
    check("penumbra_map");
}

#[test]
fn multi_point_within_bounds() {
    check("multi_point");
}

#[test]
fn layered_attenuation_within_bounds() {
    check("layered_attenuation");
}

#[test]
fn ray_traced_within_bounds() {
    check("ray_traced");
}

#[test]
fn area_subdivision_within_bounds() {
    check("area_subdivision");
}

#[test]
fn light_map_within_bounds() {
    check("light_map");
}

#[test]
fn radiosity_within_bounds() {
    check("radiosity");
}

#[test]
fn every_technique_but_the_reference_and_none_has_rows() {
    let rows = parse(TABLE, TABLE_NAME);
    let missing: Vec<&str> =
        penumbra::REGISTRY.iter().map(|t| t.name).filter(|&n| n != "reference" && n != "none" && !rows.iter().any(|r| r.technique.name == n)).collect();
    assert!(missing.is_empty(), "{TABLE_NAME} has no rows for {missing:?}: add them, and a test here that checks them");
}

#[test]
#[should_panic(expected = "table line 3: 11 columns")]
fn a_malformed_row_names_its_line() {
    parse("# a comment\n\nplane-sphere | 64x64 | 7 | none | | foreground | 0 | misclassified | 0 | | a column short", "table");
}
