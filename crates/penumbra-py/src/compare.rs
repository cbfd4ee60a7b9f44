//! `penumbra.compare`: `penumbra compare` in-process, its report as a dict with the images as
//! arrays.

use crate::frame::{array, interleave, rgb};
use crate::scene::Scene;
use penumbra::FrameImages;
use penumbra::frame::image_size;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A technique list: "all", or names.
fn technique_list(techniques: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(text) = techniques.extract::<String>() {
        return Ok(text);
    }
    let names: Vec<String> = techniques.extract().map_err(|_| PyValueError::new_err("techniques must be \"all\" or a list of technique names"))?;
    if let Some(bad) = names.iter().find(|n| n.contains(',')) {
        return Err(PyValueError::new_err(format!("techniques: '{bad}' is not a technique name")));
    }
    Ok(names.join(","))
}

/// `{technique: {key: value}}` as the CLI's `TECH.KEY=VALUE` sets.
fn technique_sets(params: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut sets = Vec::new();
    for (technique, values) in params.map(|p| p.iter()).into_iter().flatten() {
        let technique: String = technique.extract()?;
        let values = values.cast::<PyDict>().map_err(|_| PyValueError::new_err(format!("params['{technique}'] must be a dict of parameters")))?;
        for (key, value) in values.iter() {
            let key: String = key.extract()?;
            sets.push((format!("{technique}.{key}"), crate::renderer::param_text(&technique, &key, &value)?));
        }
    }
    Ok(sets)
}

/// A variant: the CLI's "TECH KEY=VALUE ..." or a (technique, {key: value}) pair.
fn variant_text(variant: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(text) = variant.extract::<String>() {
        return Ok(text);
    }
    let (technique, values): (String, Bound<'_, PyDict>) =
        variant.extract().map_err(|_| PyValueError::new_err("a variant is \"TECH KEY=VALUE ...\" or (technique, {key: value})"))?;
    let mut words = vec![technique.clone()];
    for (key, value) in values.iter() {
        let key: String = key.extract()?;
        words.push(format!("{key}={}", crate::renderer::param_text(&technique, &key, &value)?));
    }
    Ok(words.join(" "))
}

/// The image arrays of one entry: image (radiance), visibility, and against the reference the
/// signed S_l difference (technique − reference) and the FLIP map.
fn entry_images<'py>(py: Python<'py>, images: &FrameImages, against: Option<(&FrameImages, &[f32])>) -> PyResult<Bound<'py, PyDict>> {
    let (w, h) = (images.width, images.height);
    let pixels = (w * h) as usize;
    let lights = images.visibility.len();
    let dict = PyDict::new(py);
    dict.set_item("image", array(py, rgb(&images.radiance), h, w, Some(3))?)?;
    dict.set_item("visibility", array(py, interleave(&images.visibility, pixels), h, w, Some(lights))?)?;
    match against {
        Some((reference, flip)) => {
            let difference: Vec<Vec<f32>> = images.visibility.iter().zip(&reference.visibility).map(|(t, r)| t.iter().zip(r).map(|(t, r)| t - r).collect()).collect();
            dict.set_item("difference", array(py, interleave(&difference, pixels), h, w, Some(lights))?)?;
            dict.set_item("flip", array(py, flip.to_vec(), h, w, None)?)?;
        }
        None => {
            let background = penumbra_study::compare::background(images);
            dict.set_item("background", numpy::PyArray1::from_vec(py, background).reshape([h as usize, w as usize])?)?;
        }
    }
    Ok(dict)
}

use numpy::PyArrayMethods;

/// The reference and `techniques` (a list of names, or "all") on `scene`, each measured
/// against it, as `penumbra compare` does: the report (report.json's content) as a dict in
/// which each entry's `images` are arrays: `image` (H × W × 3 radiance), `visibility`
/// (H × W × L), and for techniques `difference` (S_l − the reference's) and `flip` (H × W);
/// the reference's has `background` (H × W, where no surface is seen). `variants` are
/// "TECH KEY=VALUE ..." strings or (technique, dict) pairs, `sweeps` "TECH KEY=V1,V2,..."
/// strings, `params` {technique: {key: value}} (the CLI's --set TECH.KEY=VALUE). With
/// `out=DIR` the report (report.html, report.json, PNGs) is also written there. `ao` lists
/// ambient-occlusion methods to measure against the reference's AO (the CLI's --ao: names or
/// "METHOD KEY=VALUE ..." strings), `ao_params` {key: value} for all of them or {method: {key:
/// value}} for one ("reference" for the truth); `report["ambient_occlusion"]["methods"][i]` then
/// holds `ao` and `difference` arrays and each of its `references` an `ao` array.
/// `ao_params` as `ao.KEY=VALUE` / `ao.METHOD.KEY=VALUE` assignments.
fn ao_sets(params: Option<&Bound<'_, PyDict>>) -> anyhow::Result<Vec<(String, String)>> {
    let mut sets = Vec::new();
    let Some(params) = params else { return Ok(sets) };
    let text = |owner: &str, key: &str, value: &Bound<'_, PyAny>| crate::renderer::param_text(owner, key, value).map_err(|e| anyhow::anyhow!("{e}"));
    for (key, value) in params.iter() {
        let key: String = key.extract().map_err(|_| anyhow::anyhow!("ao_params: keys are strings, got {key}"))?;
        match value.cast::<PyDict>() {
            Ok(inner) => {
                for (k, v) in inner.iter() {
                    let k: String = k.extract().map_err(|_| anyhow::anyhow!("ao_params[{key:?}]: keys are strings, got {k}"))?;
                    sets.push((format!("ao.{key}.{k}"), text(&key, &k, &v)?));
                }
            }
            Err(_) => sets.push((format!("ao.{key}"), text("ao", &key, &value)?)),
        }
    }
    Ok(sets)
}

#[pyfunction]
#[pyo3(signature = (scene, techniques = None, variants = None, sweeps = None, params = None, width = Some(512), height = None, camera = 0, terminator = "offset", exposure = 1.0, ambient = None, spp = 1, seed = 0, out = None, ao = None, ao_params = None))]
#[allow(clippy::too_many_arguments)]
pub fn compare<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    techniques: Option<&Bound<'py, PyAny>>,
    variants: Option<Vec<Bound<'py, PyAny>>>,
    sweeps: Option<Vec<String>>,
    params: Option<&Bound<'py, PyDict>>,
    width: Option<u32>,
    height: Option<u32>,
    camera: usize,
    terminator: &str,
    exposure: f32,
    ambient: Option<f32>,
    spp: u32,
    seed: u64,
    out: Option<std::path::PathBuf>,
    ao: Option<Vec<String>>,
    ao_params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    use crate::errors::IntoPy;
    let techniques = match techniques {
        None => "all".to_string(),
        Some(t) => technique_list(t)?,
    };
    let variants: Vec<String> = variants.unwrap_or_default().iter().map(variant_text).collect::<PyResult<_>>()?;
    let sweeps = sweeps.unwrap_or_default();
    let sets = technique_sets(params)?;
    if !(exposure.is_finite() && exposure > 0.0) {
        return Err(PyValueError::new_err(format!("--exposure must be a finite number > 0, got {exposure}")));
    }
    if spp == 0 {
        return Err(PyValueError::new_err("spp must be at least 1"));
    }
    let terminator = crate::renderer::parse_terminator(terminator)?;
    let scene: Bound<'py, Scene> = match scene.cast::<Scene>() {
        Ok(scene) => scene.clone(),
        Err(_) => Bound::new(py, Scene::open(py, &scene.extract::<String>().map_err(|_| PyValueError::new_err("scene must be a penumbra.Scene, a built-in name or a path"))?, &[])?)?,
    };
    let scene = scene.get();
    let ao_list = ao.unwrap_or_default().join(",");
    let plan = penumbra_study::compare::Plan::new(&techniques, &sets, &variants, &sweeps).and_then(|p| p.with_ambient_occlusion(&ao_list, &ao_sets(ao_params)?)).py_err()?;
    let request = penumbra_study::Prepare { camera, ambient, lights: scene.light_specs(), look: None };
    let (loaded, name_or_path) = (scene.loaded.clone(), scene.name_or_path.clone());
    let outcome = crate::worker::run(py, || {
        let prepared = penumbra_study::prepare((*loaded).clone(), &name_or_path, &request)?;
        let (width, height) = image_size(&prepared.cameras[camera], width, height);
        plan.check(&prepared)?;
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("out {}: cannot create the folder: {e}", dir.display()))?;
        }
        let gpu = crate::renderer::device()?;
        let settings = penumbra::FrameSettings { width, height, camera, spp, seed, terminator };
        let outcome = penumbra_study::compare::run(plan, &gpu, &prepared, &settings, exposure, out.as_deref())?;
        if let Some(dir) = &out {
            penumbra_metrics::write_report(dir, &outcome.comparison)?;
        }
        Ok(outcome)
    })?;
    let report = py.import("json")?.call_method1("loads", (penumbra_metrics::report_json(&outcome.comparison).py_err()?,))?;
    report.get_item("reference")?.set_item("images", entry_images(py, &outcome.reference, None)?)?;
    let entries = report.get_item("techniques")?;
    let entries = entries.cast::<PyList>()?;
    for (entry, (images, evaluation)) in entries.iter().zip(&outcome.techniques) {
        entry.set_item("images", entry_images(py, images, Some((&outcome.reference, &evaluation.flip_map)))?)?;
    }
    if let Some(ao) = &outcome.comparison.ambient_occlusion {
        let (w, h) = (outcome.reference.width, outcome.reference.height);
        let section = report.get_item("ambient_occlusion")?;
        for (entry, values) in section.get_item("references")?.cast::<PyList>()?.iter().zip(&outcome.ao_references) {
            entry.set_item("ao", crate::frame::array(py, values.clone(), h, w, None)?)?;
        }
        for ((entry, values), m) in section.get_item("methods")?.cast::<PyList>()?.iter().zip(&outcome.ambient_occlusion).zip(&ao.methods) {
            let truth = &outcome.ao_references[m.reference];
            entry.set_item("ao", crate::frame::array(py, values.clone(), h, w, None)?)?;
            entry.set_item("difference", crate::frame::array(py, values.iter().zip(truth).map(|(a, t)| a - t).collect(), h, w, None)?)?;
        }
    }
    Ok(report)
}
