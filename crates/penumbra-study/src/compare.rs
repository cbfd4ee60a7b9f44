//! A comparison: the reference and every chosen technique on one scene, measured against it
//! (`penumbra compare`, Python `penumbra.compare`). A [`Plan`] parses and checks every entry
//! before any device is opened; [`run`] renders and measures them, writing the report's images
//! when given a folder and keeping every buffer in memory either way.

use anyhow::{Context, bail};
use penumbra::{FrameImages, FrameSettings, Params, Renderer, TechniqueDesc};
use penumbra_metrics::{Buffers, Comparer, Comparison, Evaluation, MetricsOptions, Param, PassTiming, ReferenceEntry, TechniqueEntry, Timings};
use std::path::Path;

/// The technique every other is measured against.
pub const REFERENCE: &str = "reference";

/// One entry to render: a technique, what the report calls it, and its parameters.
pub struct Entry {
    pub desc: &'static TechniqueDesc,
    pub label: String,
    pub params: Params,
}

impl Entry {
    fn new(desc: &'static TechniqueDesc, label: String, sets: &[(String, String)]) -> anyhow::Result<Entry> {
        let params = desc.parse(sets).with_context(|| label.clone())?;
        Ok(Entry { desc, label, params })
    }
}

/// Every entry of a comparison, the reference first, parsed and checked.
pub struct Plan {
    pub entries: Vec<Entry>,
    /// The ambient-occlusion methods to measure against the reference's AO ([`Plan::with_ambient_occlusion`]).
    pub ambient_occlusion: Vec<AoPlanEntry>,
    /// `ao.reference.KEY=VALUE`: the truth's own parameters (its samples).
    pub ao_reference_sets: Vec<(String, String)>,
}

/// One ambient-occlusion method to measure: its row, label and `ao.` parameters (prefix removed).
pub struct AoPlanEntry {
    pub desc: &'static penumbra::ambient_occlusion::AoDesc,
    pub label: String,
    pub sets: Vec<(String, String)>,
}

fn split_all(words: &[String]) -> anyhow::Result<Vec<(String, String)>> {
    Ok(words.iter().map(|s| penumbra::params::split_assignment(s)).collect::<Result<_, _>>()?)
}

impl Plan {
    /// `techniques`: comma-separated names or `all` (every technique but the reference);
    /// `sets`: `TECH.KEY=VALUE` assignments; `variants`: `TECH KEY=VALUE ...` entries;
    /// `sweeps`: `TECH KEY=V1,V2,... [KEY=VALUE ...]` entries, one per value. Messages name the
    /// CLI's flags (`--techniques`, `--set`, `--variant`, `--sweep`).
    pub fn new(techniques: &str, sets: &[(String, String)], variants: &[String], sweeps: &[String]) -> anyhow::Result<Plan> {
        let names = chosen_techniques(techniques, variants.len() + sweeps.len())?;
        // `ao.…` sets are the ambient-occlusion methods' (with_ambient_occlusion).
        let sets: Vec<(String, String)> = sets.iter().filter(|(k, _)| !k.starts_with(penumbra::ambient_occlusion::KEY_PREFIX)).cloned().collect();
        let sets = &sets[..];
        for (key, _) in sets {
            let (technique, _) = key.split_once('.').with_context(|| format!("--set {key}: expected TECH.KEY=VALUE"))?;
            let variant_names: Vec<&str> = variants.iter().chain(sweeps).filter_map(|v| v.split_whitespace().next()).collect();
            if technique != REFERENCE && !names.contains(&technique) && !variant_names.contains(&technique) {
                let compared: Vec<&str> = std::iter::once(REFERENCE).chain(names.iter().copied()).chain(variant_names).collect();
                bail!("--set {key}: '{technique}' is not among the compared techniques ({})", compared.join(", "));
            }
        }
        let mut entries = Vec::new();
        for name in std::iter::once(REFERENCE).chain(names.iter().copied()) {
            entries.push(Entry::new(penumbra::registry::find(name)?, name.to_string(), &sets_for(name, sets))?);
        }
        for spec in variants {
            entries.push(variant(spec, sets)?);
        }
        for spec in sweeps {
            entries.extend(sweep(spec, sets)?);
        }
        Ok(Plan { entries, ambient_occlusion: Vec::new(), ao_reference_sets: Vec::new() })
    }

    /// Adds the ambient-occlusion methods of `list` (`--ao`): comma-separated items, each a
    /// method's name and optionally its own `KEY=VALUE` words (`gtao resolution=half`), with the
    /// `ao.KEY=VALUE` sets of `sets` (every listed method that has KEY) and `ao.METHOD.KEY=VALUE`
    /// (that method's) under them; `ao.reference.KEY=VALUE` sets the truth's. Each is checked here.
    pub fn with_ambient_occlusion(mut self, list: &str, sets: &[(String, String)]) -> anyhow::Result<Plan> {
        use penumbra::ambient_occlusion::{KEY_PREFIX, find};
        let (_, ao_sets) = penumbra::ambient_occlusion::split_sets(sets);
        let items: Vec<&str> = list.split(',').map(str::trim).filter(|i| !i.is_empty()).collect();
        let mut labels: Vec<String> = Vec::new();
        for item in &items {
            let mut words = item.split_whitespace();
            let name = words.next().expect("a non-empty item has a word");
            let desc = find(name).map_err(|e| anyhow::anyhow!("--ao: {e}"))?;
            if desc.name == REFERENCE {
                bail!("--ao: the reference's AO is always rendered as the truth; set its parameters with --set ao.reference.KEY=VALUE");
            }
            if desc.name == "none" {
                bail!("--ao: none is the baseline every method's frame is compared with; list the methods to measure");
            }
            let own = split_all(&words.map(str::to_string).collect::<Vec<_>>()).with_context(|| format!("--ao {item:?}"))?;
            let declares = |key: &str| desc.params.iter().any(|p| p.key == key);
            let mut merged: Vec<(String, String)> = Vec::new();
            let mut put = |key: &str, value: &str| {
                merged.retain(|(k, _)| k != key);
                merged.push((key.to_string(), value.to_string()));
            };
            for (key, value) in &ao_sets {
                match key.split_once('.') {
                    None if declares(key) => put(key, value),
                    Some((method, key)) if method == desc.name => put(key, value),
                    _ => {}
                }
            }
            for (key, value) in &own {
                put(key, value);
            }
            desc.parse(&merged).with_context(|| format!("--ao {item:?}"))?;
            let label = item.split_whitespace().collect::<Vec<_>>().join(" ");
            if labels.contains(&label) {
                bail!("--ao: '{label}' is listed twice");
            }
            labels.push(label.clone());
            self.ambient_occlusion.push(AoPlanEntry { desc, label, sets: merged });
        }
        for (key, _) in &ao_sets {
            if let Some((method, _)) = key.split_once('.')
                && method != REFERENCE
                && !self.ambient_occlusion.iter().any(|e| e.desc.name == method)
            {
                bail!("--set {KEY_PREFIX}{key}: '{method}' is not among the --ao methods");
            }
        }
        self.ao_reference_sets = ao_sets.iter().filter_map(|(k, v)| k.strip_prefix("reference.").map(|k| (k.to_string(), v.clone()))).collect();
        // The truth's parameters are checked once here, at any radius.
        find(REFERENCE)?.parse(&self.ao_reference_sets).context("--set ao.reference.KEY=VALUE")?;
        Ok(self)
    }

    /// Checks every entry against the scene (each technique's `check_scene`), before any GPU work.
    pub fn check(&self, scene: &penumbra_scene::Scene) -> anyhow::Result<()> {
        for entry in &self.entries {
            entry.desc.check(&entry.params, scene).with_context(|| entry.label.clone())?;
        }
        Ok(())
    }
}

/// `TECH KEY=VALUE ...`: the technique and its own sets, over `TECH.KEY=VALUE` ones.
fn variant(spec: &str, sets: &[(String, String)]) -> anyhow::Result<Entry> {
    let mut words = spec.split_whitespace();
    let name = words.next().with_context(|| "--variant: empty; expected \"TECH KEY=VALUE ...\"")?;
    let desc = penumbra::registry::find(name)?;
    if desc.name == REFERENCE {
        bail!("--variant {spec:?}: the reference is always rendered once; set its parameters with --set reference.KEY=VALUE");
    }
    let own: Vec<String> = words.map(str::to_string).collect();
    if own.is_empty() {
        bail!("--variant {spec:?}: no KEY=VALUE; list the technique in --techniques instead");
    }
    variant_entry(desc, &own, sets, &format!("--variant {spec:?}"))
}

/// The entry of `desc` with its own `KEY=VALUE` words over its `TECH.KEY=VALUE` sets, labelled
/// by those words; `flag` (the flag and its spec) names a syntax error.
fn variant_entry(desc: &'static TechniqueDesc, own: &[String], sets: &[(String, String)], flag: &str) -> anyhow::Result<Entry> {
    let own_sets = split_all(own).with_context(|| flag.to_string())?;
    let mut merged = sets_for(desc.name, sets);
    merged.retain(|(k, _)| !own_sets.iter().any(|(o, _)| o == k));
    merged.extend(own_sets);
    Entry::new(desc, format!("{} {}", desc.name, own.join(" ")), &merged)
}

/// `TECH KEY=V1,V2,... [KEY=VALUE ...]`: one entry per value, in the order given, each exactly
/// the `--variant` with that value in place of the list (so labelled alike).
fn sweep(spec: &str, sets: &[(String, String)]) -> anyhow::Result<Vec<Entry>> {
    let flag = format!("--sweep {spec:?}");
    let mut words = spec.split_whitespace();
    let name = words.next().with_context(|| "--sweep: empty; expected \"TECH KEY=V1,V2,... [KEY=VALUE ...]\"")?;
    let desc = penumbra::registry::find(name).with_context(|| flag.clone())?;
    if desc.name == REFERENCE {
        bail!("{flag}: the reference is always rendered once; set its parameters with --set reference.KEY=VALUE");
    }
    let own: Vec<String> = words.map(str::to_string).collect();
    let assignments = split_all(&own).with_context(|| flag.clone())?;
    let (swept, key, values) = swept_list(&flag, &assignments)?;
    values
        .iter()
        .map(|value| {
            let mut words = own.clone();
            words[swept] = format!("{key}={value}");
            variant_entry(desc, &words, sets, &flag).with_context(|| flag.clone())
        })
        .collect()
}

/// The one `KEY=V1,V2,...` word of a sweep: its position, key and values (none empty, none
/// twice, so every entry's label is its own).
fn swept_list<'a>(flag: &str, assignments: &'a [(String, String)]) -> anyhow::Result<(usize, &'a str, Vec<&'a str>)> {
    let lists: Vec<usize> = (0..assignments.len()).filter(|&i| assignments[i].1.contains(',')).collect();
    let swept = match lists[..] {
        [i] => i,
        [] => bail!("{flag}: no KEY=V1,V2,... list to sweep; for a single value use --variant"),
        _ => {
            let keys: Vec<&str> = lists.iter().map(|&i| assignments[i].0.as_str()).collect();
            bail!(
                "{flag}: {} comma lists ({}); a sweep varies exactly one parameter (a fixed value with commas goes in --set TECH.KEY=VALUE)",
                keys.len(),
                keys.join(", ")
            );
        }
    };
    let (key, list) = &assignments[swept];
    let values: Vec<&str> = list.split(',').map(str::trim).collect();
    if values.iter().any(|v| v.is_empty()) {
        bail!("{flag}: {key}={list} has an empty value");
    }
    if let Some(twice) = values.iter().enumerate().find_map(|(i, v)| values[..i].contains(v).then_some(v)) {
        bail!("{flag}: {key}={twice} is listed twice");
    }
    Ok((swept, key.as_str(), values))
}

/// Splits `TECH.KEY=VALUE` assignments into `technique`'s `KEY=VALUE` list.
fn sets_for(technique: &str, sets: &[(String, String)]) -> Vec<(String, String)> {
    sets.iter()
        .filter_map(|(k, v)| k.split_once('.').filter(|(t, _)| *t == technique).map(|(_, key)| (key.to_string(), v.clone())))
        .collect()
}

fn chosen_techniques(list: &str, variants: usize) -> anyhow::Result<Vec<&'static str>> {
    if list == "all" {
        return Ok(penumbra::REGISTRY.iter().map(|t| t.name).filter(|n| *n != REFERENCE).collect());
    }
    let mut names = Vec::new();
    for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let desc = penumbra::registry::find(name)?;
        if desc.name == REFERENCE {
            bail!("--techniques: the reference is always rendered; list the techniques to compare with it");
        }
        if names.contains(&desc.name) {
            bail!("--techniques: '{name}' is listed twice");
        }
        names.push(desc.name);
    }
    if names.is_empty() && variants == 0 {
        bail!("--techniques: no technique named");
    }
    Ok(names)
}

/// A frame's pass times as the report writes them.
pub fn timings(frame_timings: &[penumbra_gpu::PassTime]) -> Timings {
    Timings::new(
        frame_timings
            .iter()
            .map(|t| PassTiming {
                label: t.label.clone(),
                milliseconds: t.milliseconds,
                source: match t.source {
                    penumbra_gpu::TimingSource::Gpu => penumbra_metrics::TimingSource::GpuTimestamps,
                    penumbra_gpu::TimingSource::WallClock => penumbra_metrics::TimingSource::WallClock,
                },
            })
            .collect(),
    )
}

/// The parameters that change anything for this scene (`TechniqueDesc::applies`), each marked
/// as set by the user or left at its default.
fn applicable_params(technique: &penumbra::BuiltTechnique<'_>, scene: &penumbra_scene::Scene) -> Vec<Param> {
    let params = &technique.params;
    params
        .entries()
        .into_iter()
        .filter(|(key, _, _)| (technique.desc.applies)(key, params, scene))
        .map(|(key, value, set)| if set { Param::new(key, value) } else { Param::default_value(key, value) })
        .collect()
}

/// Why S_l gives nothing to rank: no light reaches any surface the camera sees, so the
/// reference's S_l is 0 (or there is no surface) everywhere.
fn nothing_to_measure(reference: &FrameImages) -> Option<String> {
    let foreground: Vec<usize> = (0..reference.ws_position.len()).filter(|&i| reference.ws_position[i].is_some()).collect();
    if foreground.is_empty() {
        return Some("the camera sees no surface".into());
    }
    let reached = reference.visibility.iter().any(|s| foreground.iter().any(|&i| s[i] > 0.0));
    (!reached).then(|| "no light reaches a surface the camera sees (S_l is 0 everywhere in the reference)".into())
}

/// A frame's S_l and radiance as the metrics read them.
pub fn buffers(images: &FrameImages) -> Buffers<'_> {
    Buffers { width: images.width, height: images.height, visibility: &images.visibility, radiance: &images.radiance }
}

/// Where the reference sees no surface: excluded from every metric.
pub fn background(reference: &FrameImages) -> Vec<bool> {
    reference.ws_position.iter().map(Option::is_none).collect()
}

/// A comparison's report with every buffer behind it.
pub struct Outcome {
    /// report.json's content (its image names those [`run`] wrote, or would have written).
    pub comparison: Comparison,
    pub reference: FrameImages,
    /// Each technique entry's frame and evaluation (its FLIP map), in the report's order.
    pub techniques: Vec<(FrameImages, Evaluation)>,
    /// Each ambient-occlusion method's AO per pixel, in the report's order, and each truth's
    /// (`references`, indexed by the methods' `reference`).
    pub ambient_occlusion: Vec<Vec<f32>>,
    pub ao_references: Vec<Vec<f32>>,
}

/// Renders every entry of `plan` on `scene` (a timed frame after an untimed one, but for the
/// reference), measures each against the reference, and writes the images into `out` when
/// given (the caller writes the report itself, [`penumbra_metrics::write_report`]).
pub fn run(plan: Plan, gpu: &penumbra_gpu::GpuContext, scene: &penumbra_scene::Scene, settings: &FrameSettings, exposure: f32, out: Option<&Path>) -> anyhow::Result<Outcome> {
    let renderer = Renderer::new(gpu, scene, settings)?;
    let progress = indicatif::ProgressBar::new((plan.entries.len() + plan.ambient_occlusion.len()) as u64)
        .with_style(indicatif::ProgressStyle::with_template("{msg:30} {bar:30} {pos}/{len} techniques").expect("valid template"));
    struct Run {
        name: String,
        label: String,
        params: Vec<Param>,
        materials: Option<String>,
        baseline: bool,
        images: FrameImages,
        timings: Timings,
    }
    let mut runs = Vec::new();
    let (ao_plan, ao_reference_sets) = (plan.ambient_occlusion, plan.ao_reference_sets);
    for entry in plan.entries {
        progress.set_message(format!("compare: {}", entry.label));
        let mut technique = entry.desc.build(entry.params, &renderer)?;
        if entry.desc.name != REFERENCE {
            // One untimed frame first: drivers compile shaders at their first draw (Mesa's cache
            // cold, a one-off second on lavapipe), which is not the technique's frame time. The
            // reference is CPU work with nothing to warm up, and the most expensive frame.
            renderer.render(&mut technique)?;
        }
        let frame = renderer.render(&mut technique)?;
        let timings = timings(&frame.timings);
        runs.push(Run {
            name: entry.desc.name.to_string(),
            label: entry.label,
            params: applicable_params(&technique, scene),
            materials: entry.desc.materials.for_scene(scene),
            baseline: entry.desc.baseline,
            images: renderer.read_images(frame)?,
            timings,
        });
        progress.inc(1);
    }
    let ao = if ao_plan.is_empty() { None } else { Some(run_ambient_occlusion(&renderer, &ao_plan, &ao_reference_sets, &progress)?) };
    progress.finish_and_clear();

    let reference = runs.remove(0);
    let nothing = nothing_to_measure(&reference.images);
    if let Some(why) = &nothing {
        log::warn!("compare: nothing to measure: {why}; the report ranks no technique");
    }
    let background = background(&reference.images);
    let options = MetricsOptions { exposure, ..Default::default() };
    let comparer = Comparer::new(buffers(&reference.images), &background, options)?;
    let reference_entry = ReferenceEntry {
        name: reference.name.clone(),
        params: reference.params,
        materials: reference.materials,
        images: match out {
            Some(dir) => comparer.write_reference_images(dir, REFERENCE)?,
            None => comparer.reference_image_names(REFERENCE),
        },
        timings: reference.timings,
    };
    let mut entries = Vec::new();
    let mut frames = Vec::new();
    for (i, run) in runs.into_iter().enumerate() {
        let evaluation = comparer.evaluate(buffers(&run.images))?;
        let stem = format!("{i}-{}", run.name);
        let images = match out {
            Some(dir) => comparer.write_technique_images(dir, &stem, buffers(&run.images), &evaluation)?,
            None => comparer.technique_image_names(&stem),
        };
        entries.push(TechniqueEntry {
            name: run.name,
            label: run.label,
            params: run.params,
            materials: run.materials,
            images,
            metrics: evaluation.metrics.clone(),
            timings: run.timings,
            baseline: run.baseline,
        });
        frames.push((run.images, evaluation));
    }
    let (ambient_occlusion, ao_values, ao_references) = match ao {
        None => (None, Vec::new(), Vec::new()),
        Some(ao) => {
            let (w, h) = (settings.width, settings.height);
            let mut references = Vec::new();
            for (i, truth) in ao.references.iter().enumerate() {
                let image = match out {
                    Some(dir) => penumbra_metrics::write_ao_reference_image(dir, i, &truth.values, w, h)?,
                    None => penumbra_metrics::ao_reference_image_name(i),
                };
                references.push(penumbra_metrics::AoReference { params: truth.params.clone(), radius: truth.radius, image, timings: truth.timings.clone() });
            }
            let mut methods = Vec::new();
            for (i, run) in ao.methods.iter().enumerate() {
                let truth = &ao.references[run.reference].values;
                let images = match out {
                    Some(dir) => penumbra_metrics::write_ao_images(dir, i, &run.name, truth, &run.values, &background, w, h)?,
                    None => penumbra_metrics::ao_image_names(i, &run.name),
                };
                methods.push(penumbra_metrics::AoEntry {
                    name: run.name.clone(),
                    label: run.label.clone(),
                    params: run.params.clone(),
                    radius: ao.references[run.reference].radius,
                    reference: run.reference,
                    images,
                    metrics: penumbra_metrics::ao_metrics(truth, &run.values, &background)?,
                    timings: run.timings.clone(),
                    ao_ms: run.ao_ms,
                });
            }
            let comparison = penumbra_metrics::AoComparison { references, methods, baseline_frame_ms: ao.baseline_frame_ms };
            (Some(comparison), ao.methods.into_iter().map(|m| m.values).collect(), ao.references.into_iter().map(|r| r.values).collect())
        }
    };
    let comparison = Comparison {
        scene: scene.name.clone(),
        width: settings.width,
        height: settings.height,
        device: gpu.describe(),
        options: *comparer.options(),
        reference: reference_entry,
        techniques: entries,
        nothing_to_measure: nothing,
        ambient_occlusion,
    };
    drop(comparer);
    Ok(Outcome { comparison, reference: reference.images, techniques: frames, ambient_occlusion: ao_values, ao_references })
}

/// One ambient-occlusion frame's result.
struct AoRun {
    name: String,
    label: String,
    params: Vec<Param>,
    reference: usize,
    values: Vec<f32>,
    timings: Timings,
    ao_ms: f64,
}

/// The truth at one radius.
struct AoTruth {
    radius: Option<f64>,
    params: Vec<Param>,
    values: Vec<f32>,
    timings: Timings,
}

struct AoRuns {
    methods: Vec<AoRun>,
    references: Vec<AoTruth>,
    baseline_frame_ms: f64,
}

/// The AO methods' frames (technique `none` with each method, an untimed frame first), the
/// frame without AO, and the reference's AO at every radius they use.
fn run_ambient_occlusion<'s>(renderer: &Renderer<'s>, plan: &[AoPlanEntry], reference_sets: &[(String, String)], progress: &indicatif::ProgressBar) -> anyhow::Result<AoRuns> {
    let none = penumbra::registry::find("none")?;
    let mut technique = none.build(none.parse(&[])?, renderer)?;
    let mut frame = |mut ao: penumbra::ambient_occlusion::BuiltAo<'s>, warm: bool| -> anyhow::Result<(Vec<f32>, Timings)> {
        if warm {
            renderer.render_with(&mut technique, &mut ao)?;
        }
        let rendered = renderer.render_with(&mut technique, &mut ao)?;
        let timings = timings(&rendered.timings);
        Ok((renderer.read_images(rendered)?.ambient_occlusion, timings))
    };
    let (_, baseline) = frame(penumbra::ambient_occlusion::BuiltAo::none(), true)?;
    let mut methods = Vec::new();
    let mut radii: Vec<f32> = Vec::new();
    for entry in plan {
        progress.set_message(format!("compare: ao {}", entry.label));
        let built = renderer.build_ambient_occlusion(entry.desc.name, &entry.sets)?;
        let radius = built.truth(renderer.settings.seed).radius;
        let params = built.params.entries().into_iter().map(|(k, v, set)| if set { Param::new(k, v) } else { Param::default_value(k, v) }).collect();
        let (values, timings) = frame(built, true)?;
        let ao_ms = timings.passes().iter().filter(|p| p.label.starts_with("ambient_occlusion/")).map(|p| p.milliseconds).sum();
        let reference = match radii.iter().position(|r| r.to_bits() == radius.to_bits()) {
            Some(i) => i,
            None => {
                radii.push(radius);
                radii.len() - 1
            }
        };
        methods.push(AoRun { name: entry.desc.name.to_string(), label: entry.label.clone(), params, reference, values, timings, ao_ms });
        progress.inc(1);
    }
    let mut references = Vec::new();
    for &radius in &radii {
        progress.set_message(format!("compare: ao reference, radius {radius}"));
        let mut sets: Vec<(String, String)> = reference_sets.iter().filter(|(k, _)| k != "radius").cloned().collect();
        sets.push(("radius".into(), if radius.is_finite() { radius.to_string() } else { "inf".into() }));
        let built = renderer.build_ambient_occlusion(REFERENCE, &sets)?;
        let params = built.params.entries().into_iter().map(|(k, v, set)| if set { Param::new(k, v) } else { Param::default_value(k, v) }).collect();
        let (values, timings) = frame(built, false)?;
        references.push(AoTruth { radius: radius.is_finite().then_some(radius as f64), params, values, timings });
    }
    Ok(AoRuns { methods, references, baseline_frame_ms: baseline.total_ms() })
}
