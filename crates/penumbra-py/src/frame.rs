//! `penumbra.Frame`: one rendered frame's buffers as numpy arrays (rows top to bottom, linear
//! values), its pass timings, and its debug AOVs on request.

use crate::renderer::{PyRenderer, Rendered};
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyWeakrefMethods, PyWeakrefReference};
use std::collections::HashMap;
use std::sync::Mutex;

/// The buffers of one frame, as `penumbra render` writes them: `radiance` (H × W × 3, the
/// `--out x.exr` image), `visibility` (H × W × L, S_l per light), `depth` (H × W, camera
/// distance, +inf on background), `normal` (H × W × 3, world space), `ambient_occlusion`
/// (H × W, AO of the frame's method, 1 without one and at the background).
#[pyclass(module = "penumbra", frozen)]
pub struct Frame {
    #[pyo3(get)]
    technique: &'static str,
    #[pyo3(get)]
    width: u32,
    #[pyo3(get)]
    height: u32,
    #[pyo3(get)]
    radiance: Py<PyAny>,
    #[pyo3(get)]
    visibility: Py<PyAny>,
    #[pyo3(get)]
    depth: Py<PyAny>,
    #[pyo3(get)]
    normal: Py<PyAny>,
    #[pyo3(get)]
    ambient_occlusion: Py<PyAny>,
    timings: Vec<(String, f64)>,
    /// Wall-clock milliseconds of the native frame and readback, without Python's part.
    #[pyo3(get)]
    render_ms: f64,
    params: Vec<(String, String)>,
    exposure: f32,
    /// The renderer, weakly: a frame kept in a list must not keep a device's scene alive.
    renderer: Py<PyWeakrefReference>,
    generation: u64,
    debug: Mutex<HashMap<String, Py<PyAny>>>,
}

/// `values` (row-major, `channels` interleaved per pixel) as an H × W × C (or H × W) array.
pub fn array<'py>(py: Python<'py>, values: Vec<f32>, height: u32, width: u32, channels: Option<usize>) -> PyResult<Py<PyAny>> {
    let flat = PyArray1::from_vec(py, values);
    let shaped = match channels {
        Some(c) => flat.reshape([height as usize, width as usize, c])?.into_any(),
        None => flat.reshape([height as usize, width as usize])?.into_any(),
    };
    Ok(shaped.unbind())
}

pub fn rgb(values: &[glam::Vec3]) -> Vec<f32> {
    values.iter().flat_map(|v| v.to_array()).collect()
}

/// Planes (one Vec per channel) interleaved per pixel.
pub fn interleave(planes: &[Vec<f32>], pixels: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(planes.len() * pixels);
    for i in 0..pixels {
        out.extend(planes.iter().map(|p| p[i]));
    }
    out
}

impl Frame {
    pub fn new(py: Python<'_>, renderer: &Bound<'_, PyRenderer>, technique: &'static str, rendered: Rendered, exposure: f32) -> PyResult<Frame> {
        let Rendered { images, timings, params, generation, render_ms } = rendered;
        let (w, h) = (images.width, images.height);
        let pixels = (w * h) as usize;
        Ok(Frame {
            technique,
            width: w,
            height: h,
            radiance: array(py, rgb(&images.radiance), h, w, Some(3))?,
            visibility: array(py, interleave(&images.visibility, pixels), h, w, Some(images.visibility.len()))?,
            depth: array(py, images.depth, h, w, None)?,
            normal: array(py, rgb(&images.ws_normal), h, w, Some(3))?,
            ambient_occlusion: array(py, images.ambient_occlusion, h, w, None)?,
            timings,
            render_ms,
            params,
            exposure,
            renderer: PyWeakrefReference::new(renderer)?.unbind(),
            generation,
            debug: Mutex::new(HashMap::new()),
        })
    }
}

#[pymethods]
impl Frame {
    /// Milliseconds per pass, in the order they ran (`penumbra bench`'s passes).
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (label, ms) in &self.timings {
            let before: f64 = dict.get_item(label)?.map(|v| v.extract()).transpose()?.unwrap_or(0.0);
            dict.set_item(label, before + ms)?;
        }
        Ok(dict)
    }

    /// Every parameter of the technique with the value it rendered with.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (key, value) in &self.params {
            dict.set_item(key, value)?;
        }
        Ok(dict)
    }

    /// An AOV by the name `render --aov` takes: visibility, radiance, depth, normal,
    /// ambient_occlusion, or one of
    /// the technique's debug AOVs (`penumbra.techniques()`), H × W × C. A debug AOV is drawn
    /// from the renderer's state, so it can only be asked while this is its last frame.
    fn aov(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        match name {
            "visibility" => return Ok(self.visibility.clone_ref(py)),
            "radiance" => return Ok(self.radiance.clone_ref(py)),
            "depth" => return Ok(self.depth.clone_ref(py)),
            "normal" => return Ok(self.normal.clone_ref(py)),
            "ambient_occlusion" => return Ok(self.ambient_occlusion.clone_ref(py)),
            _ => {}
        }
        if let Some(kept) = self.debug.lock().expect("no panics while held").get(name) {
            return Ok(kept.clone_ref(py));
        }
        let desc = penumbra::registry::find(self.technique).expect("a rendered technique is registered");
        if desc.debug_aov(name).is_none() {
            let known: Vec<&str> = ["visibility", "radiance", "depth", "normal", "ambient_occlusion"].into_iter().chain(desc.debug_aovs.iter().map(|a| a.name)).collect();
            return Err(PyValueError::new_err(format!("unknown AOV kind '{name}'; known kinds for {}: {}", desc.name, known.join(", "))));
        }
        let Some(renderer) = self.renderer.bind(py).upgrade_as::<PyRenderer>()? else {
            return Err(PyValueError::new_err(format!("debug AOV '{name}': the frame's Renderer is gone")));
        };
        let renderer = renderer.get();
        let mut guard = renderer.lock()?;
        let inner = &mut *guard;
        let generation = self.generation;
        let (w, h, channels) = crate::worker::run(py, || inner.debug_aov(name, generation))?;
        let planes: Vec<Vec<f32>> = channels.into_iter().map(|(_, c)| c).collect();
        let image = array(py, interleave(&planes, (w * h) as usize), h, w, Some(planes.len()))?;
        self.debug.lock().expect("no panics while held").insert(name.to_string(), image.clone_ref(py));
        Ok(image)
    }

    /// The frame as a PNG file's bytes: radiance × the renderer's exposure, sRGB-encoded.
    fn png<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let radiance = self.radiance.bind(py).cast::<PyArray3<f32>>()?.readonly();
        let linear: &[glam::Vec3] = bytemuck::cast_slice(radiance.as_slice()?);
        let srgb8 = penumbra_metrics::tonemap_srgb8(linear, self.exposure);
        let mut bytes = Vec::new();
        let encoder = image::codecs::png::PngEncoder::new(&mut bytes);
        image::ImageEncoder::write_image(encoder, &srgb8, self.width, self.height, image::ExtendedColorType::Rgb8)
            .map_err(|e| PyValueError::new_err(format!("encoding the PNG: {e}")))?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// What a notebook shows.
    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.png(py)
    }

    fn __repr__(&self) -> String {
        let total: f64 = self.timings.iter().map(|(_, ms)| ms).sum();
        format!("Frame({}, {}x{}, {total:.2} ms)", self.technique, self.width, self.height)
    }
}
