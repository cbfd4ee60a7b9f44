//! The native half of `penumbra.sweep` (python/penumbra/sweep.py): a scene's reference, and
//! one (scene, technique) group of cells measured against it. Both run wherever the caller
//! runs them: in-process, or as Ray tasks, which is why a [`Reference`] pickles.

use crate::renderer::PyRenderer;
use penumbra_metrics::{Buffers, Comparer, MetricsOptions};
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// What a pickled reference holds: (width, height, lights, S_l, radiance, background bytes).
type ReferenceState<'py> = (u32, u32, usize, Bound<'py, PyBytes>, Bound<'py, PyBytes>, Bound<'py, PyBytes>);

/// A scene's reference frame as the metrics need it: S_l per light, radiance, and where no
/// surface is seen. Pickles (to bytes), so that Ray keeps one copy per scene in its object
/// store and every group task of the scene reads it.
#[pyclass(module = "penumbra", frozen)]
pub struct Reference {
    width: u32,
    height: u32,
    visibility: Vec<Vec<f32>>,
    radiance: Vec<glam::Vec3>,
    background: Vec<bool>,
}

fn f32_bytes(values: impl Iterator<Item = f32>) -> Vec<u8> {
    values.flat_map(f32::to_le_bytes).collect()
}

fn f32s(bytes: &[u8]) -> PyResult<Vec<f32>> {
    if !bytes.len().is_multiple_of(4) {
        return Err(PyValueError::new_err("a pickled penumbra Reference is damaged"));
    }
    Ok(bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

#[pymethods]
impl Reference {
    #[getter]
    fn width(&self) -> u32 {
        self.width
    }

    #[getter]
    fn height(&self) -> u32 {
        self.height
    }

    /// Pickled as its bits, so that an unpickled reference measures exactly as the original.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, ReferenceState<'py>)> {
        let py = slf.py();
        let this = slf.get();
        let visibility = f32_bytes(this.visibility.iter().flatten().copied());
        let radiance = f32_bytes(this.radiance.iter().flat_map(|v| v.to_array()));
        let background: Vec<u8> = this.background.iter().map(|&b| b as u8).collect();
        Ok((
            py.import("penumbra._native")?.getattr("_restore_reference")?,
            (this.width, this.height, this.visibility.len(), PyBytes::new(py, &visibility), PyBytes::new(py, &radiance), PyBytes::new(py, &background)),
        ))
    }

    fn __repr__(&self) -> String {
        format!("Reference({}x{}, {} light(s))", self.width, self.height, self.visibility.len())
    }
}

/// Unpickles a [`Reference`] from its bits (`Reference.__reduce__`).
#[pyfunction]
pub fn _restore_reference(width: u32, height: u32, lights: usize, visibility: &[u8], radiance: &[u8], background: &[u8]) -> PyResult<Reference> {
    let pixels = (width * height) as usize;
    let visibility = f32s(visibility)?;
    let radiance = f32s(radiance)?;
    if visibility.len() != pixels * lights || radiance.len() != pixels * 3 || background.len() != pixels {
        return Err(PyValueError::new_err("a pickled penumbra Reference is damaged"));
    }
    Ok(Reference {
        width,
        height,
        visibility: visibility.chunks_exact(pixels.max(1)).map(<[f32]>::to_vec).collect(),
        radiance: radiance.chunks_exact(3).map(|c| glam::Vec3::new(c[0], c[1], c[2])).collect(),
        background: background.iter().map(|&b| b != 0).collect(),
    })
}

/// The reference frame of `renderer`'s scene, with the reference's `params`.
#[pyfunction]
#[pyo3(signature = (renderer, params = None, spp = 1, seed = 0))]
pub fn sweep_reference(py: Python<'_>, renderer: &Bound<'_, PyRenderer>, params: Option<&Bound<'_, PyDict>>, spp: u32, seed: u64) -> PyResult<Reference> {
    let mut guard = renderer.get().lock()?;
    let inner = &mut *guard;
    let request = inner.request(penumbra_study::compare::REFERENCE, params, spp, seed, "none", None)?;
    let images = crate::worker::run(py, || inner.render(request, false))?.images;
    Ok(Reference {
        width: images.width,
        height: images.height,
        background: penumbra_study::compare::background(&images),
        visibility: images.visibility,
        radiance: images.radiance,
    })
}

/// One (scene, technique) group: a row per parameter set, in order, each the technique
/// rendered (a timed frame after an untimed one) and measured against `reference`. A cell
/// that fails is a row with its `error` (the metrics None); Ctrl-C stops the whole group.
#[pyfunction]
#[pyo3(signature = (renderer, reference, scene, technique, param_sets, spp = 1, seed = 0))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_cells<'py>(
    py: Python<'py>,
    renderer: &Bound<'py, PyRenderer>,
    reference: &Reference,
    scene: &str,
    technique: &str,
    param_sets: Vec<Bound<'py, PyDict>>,
    spp: u32,
    seed: u64,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let buffers = Buffers { width: reference.width, height: reference.height, visibility: &reference.visibility, radiance: &reference.radiance };
    let comparer = Comparer::new(buffers, &reference.background, MetricsOptions::default()).map_err(|e| crate::errors::to_py(e.into()))?;
    let mut guard = renderer.get().lock()?;
    let inner = &mut *guard;
    let mut rows = Vec::with_capacity(param_sets.len());
    for params in param_sets {
        let row = PyDict::new(py);
        row.set_item("scene", scene)?;
        row.set_item("technique", technique)?;
        row.set_item("params", params.copy()?)?;
        let measured = inner.request(technique, Some(&params), spp, seed, "none", None).and_then(|request| {
            crate::worker::run(py, || {
                let rendered = inner.render(request, true)?;
                let evaluation = comparer.evaluate(penumbra_study::compare::buffers(&rendered.images))?;
                Ok((evaluation.metrics, rendered.timings.iter().map(|(_, ms)| ms).sum::<f64>()))
            })
        });
        let (metrics, frame_ms, error) = match measured {
            Ok((metrics, frame_ms)) => (Some(metrics), Some(frame_ms), None),
            Err(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => return Err(e),
            Err(e) => (None, None, Some(e.value(py).str()?.to_string())),
        };
        let v = metrics.as_ref().map(|m| &m.visibility.all_lights);
        row.set_item("visibility_rmse", v.map(|v| v.rmse))?;
        row.set_item("visibility_mae", v.map(|v| v.mae))?;
        row.set_item("misclassified", v.map(|v| v.misclassified_fraction))?;
        row.set_item("boundary_misclassified", v.map(|v| v.boundary_misclassified_fraction))?;
        row.set_item("flip_mean", metrics.as_ref().map(|m| m.image.flip_mean))?;
        row.set_item("psnr_srgb8_db", metrics.as_ref().and_then(|m| m.image.psnr_srgb8_db))?;
        row.set_item("frame_ms", frame_ms)?;
        row.set_item("error", error)?;
        rows.push(row);
    }
    Ok(rows)
}
