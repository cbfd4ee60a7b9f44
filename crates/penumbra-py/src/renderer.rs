//! `penumbra.Renderer`: one scene on the device at one size, with the techniques built over it
//! kept across `render` calls (what a camera move or a new seed invalidates is rebuilt).

use crate::errors::IntoPy;
use crate::frame::Frame;
use crate::scene::Scene;
use penumbra::frame::{Terminator, image_size};
use penumbra::{BuiltTechnique, FrameImages, FrameSettings, Params, TechniqueDesc};
use penumbra_gpu::GpuContext;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex};

/// How many built techniques a renderer keeps (least recently rendered dropped first): enough
/// for a notebook's back and forth between a few, without holding every map of a long sweep.
const KEPT_TECHNIQUES: usize = 4;

/// What one frame renderer is made for: the device, the prepared scene and the settings.
pub struct Stage {
    gpu: Arc<GpuContext>,
    scene: Arc<penumbra_scene::Scene>,
    settings: FrameSettings,
}

self_cell::self_cell!(
    /// The frame renderer over a [`Stage`] (it borrows the device and the scene).
    pub struct LiveRenderer {
        owner: Stage,
        #[covariant]
        dependent: Renderer,
    }
);

/// What is built over one frame renderer: the techniques, the most recently rendered last, and
/// the ambient-occlusion method the last frame ran with its request (name and parameters), so
/// that the same request does not rebuild it.
pub struct Built<'a> {
    techniques: Vec<BuiltTechnique<'a>>,
    ao: Option<((&'static str, Vec<(String, String)>), penumbra::ambient_occlusion::BuiltAo<'a>)>,
}

self_cell::self_cell!(
    /// A frame renderer and the techniques built over it (they borrow it).
    pub struct Live {
        owner: LiveRenderer,
        #[not_covariant]
        dependent: Built,
    }
);

use penumbra::Renderer;

/// The device every renderer of this process shares, opened at the first need and kept for
/// the process's life: opening it is the slowest part of a first render (a second on
/// lavapipe), which a sweep's cells, each a renderer of its own, would otherwise pay each.
static DEVICE: Mutex<Option<Arc<GpuContext>>> = Mutex::new(None);

pub fn device() -> anyhow::Result<Arc<GpuContext>> {
    let mut shared = DEVICE.lock().expect("no panics while held");
    if let Some(gpu) = shared.as_ref() {
        return Ok(gpu.clone());
    }
    let gpu = Arc::new(GpuContext::new()?);
    *shared = Some(gpu.clone());
    Ok(gpu)
}

/// A debug AOV as (width, height, its channels by name).
pub type DebugImage = (u32, u32, Vec<(String, Vec<f32>)>);

/// A technique request, parsed and checked before any device work.
pub struct Request {
    pub desc: &'static TechniqueDesc,
    pub params: Params,
    pub spp: u32,
    pub seed: u64,
    /// The ambient-occlusion method and its parameters (`ao.` keys without the prefix).
    pub ao: penumbra_study::AoRequest,
}

/// One rendered frame as the CPU has it, with what a [`Frame`] reports about it.
pub struct Rendered {
    pub images: FrameImages,
    pub timings: Vec<(String, f64)>,
    pub params: Vec<(String, String)>,
    pub generation: u64,
    /// Wall-clock milliseconds of the frame and its readback (`Renderer::render` +
    /// `read_images`): the bare frame a Python call's overhead is measured against.
    pub render_ms: f64,
}

pub struct Inner {
    gpu: Option<Arc<GpuContext>>,
    name_or_path: String,
    loaded: Arc<penumbra_scene::Scene>,
    prepare: penumbra_study::Prepare,
    size: (Option<u32>, Option<u32>),
    terminator: Terminator,
    pub exposure: f32,
    /// The scene as the frame renders it (camera, lights, look applied, validated).
    prepared: Arc<penumbra_scene::Scene>,
    pub width: u32,
    pub height: u32,
    live: Option<Live>,
    /// Counts renders, so that a [`Frame`] knows whether it is still the renderer's last one
    /// (its debug AOVs can only be drawn then).
    pub generation: u64,
}

impl Inner {
    /// Prepares the scene for the current camera, look, lights and ambient; sizes the image.
    fn prepare_scene(&mut self) -> anyhow::Result<()> {
        let prepared = penumbra_study::prepare((*self.loaded).clone(), &self.name_or_path, &self.prepare)?;
        let (width, height) = image_size(&prepared.cameras[self.prepare.camera], self.size.0, self.size.1);
        if width == 0 || height == 0 {
            anyhow::bail!("width and height must be at least 1 pixel, got {width}x{height}");
        }
        (self.prepared, self.width, self.height) = (Arc::new(prepared), width, height);
        self.live = None;
        Ok(())
    }

    pub fn scene(&self) -> &Arc<penumbra_scene::Scene> {
        &self.prepared
    }

    pub fn name_or_path(&self) -> &str {
        &self.name_or_path
    }

    fn gpu(&mut self) -> anyhow::Result<Arc<GpuContext>> {
        if self.gpu.is_none() {
            self.gpu = Some(device()?);
        }
        Ok(self.gpu.clone().expect("set above"))
    }

    /// The technique parameters from a Python dict of str, bool, int or float values, and the
    /// ambient-occlusion method `ao` with its `ao_params` (keys without `ao.`).
    pub fn request(&self, technique: &str, params: Option<&Bound<'_, PyDict>>, spp: u32, seed: u64, ao: &str, ao_params: Option<&Bound<'_, PyDict>>) -> PyResult<Request> {
        if spp == 0 {
            return Err(PyValueError::new_err("spp must be at least 1"));
        }
        let desc = penumbra::registry::find(technique).py_err()?;
        let params = desc.parse(&dict_sets(technique, params, "")?).py_err()?;
        desc.check(&params, &self.prepared).py_err()?;
        let ao = penumbra_study::AoRequest::parse(ao, &dict_sets(ao, ao_params, penumbra::ambient_occlusion::KEY_PREFIX)?).py_err()?;
        Ok(Request { desc, params, spp, seed, ao })
    }

    /// Renders one frame of `request` (building the frame renderer and the technique unless
    /// they are kept from an earlier call), read back to the CPU; with `warm_up`, after one
    /// untimed frame when the technique is new (drivers compile shaders at the first draw, which
    /// is not the technique's frame time: what `compare` does).
    pub fn render(&mut self, request: Request, warm_up: bool) -> anyhow::Result<Rendered> {
        let settings = FrameSettings { width: self.width, height: self.height, camera: self.prepare.camera, spp: request.spp, seed: request.seed, terminator: self.terminator };
        let reusable = self.live.as_ref().is_some_and(|live| {
            let s = &live.borrow_owner().borrow_owner().settings;
            (s.spp, s.seed) == (settings.spp, settings.seed)
        });
        if !reusable {
            self.live = None;
            let stage = Stage { gpu: self.gpu()?, scene: self.prepared.clone(), settings };
            let renderer = LiveRenderer::try_new(stage, |stage| Renderer::new(&stage.gpu, &stage.scene, &stage.settings))?;
            self.live = Some(Live::new(renderer, |_| Built { techniques: Vec::new(), ao: None }));
        }
        self.generation += 1;
        let generation = self.generation;
        let live = self.live.as_mut().expect("made above");
        let ao_key = (request.ao.desc.name, request.ao.sets.clone());
        live.with_dependent_mut(|owner, built| {
            let renderer = owner.borrow_dependent();
            if built.ao.as_ref().map(|(key, _)| key) != Some(&ao_key) {
                built.ao = None;
                built.ao = Some((ao_key, request.ao.build(renderer)?));
            }
            let Built { techniques: built, ao } = built;
            let (_, ao) = ao.as_mut().expect("built above");
            match built.iter().position(|t| t.desc.name == request.desc.name && t.params == request.params) {
                Some(i) => {
                    let kept = built.remove(i);
                    built.push(kept);
                }
                None => {
                    if built.len() == KEPT_TECHNIQUES {
                        built.remove(0);
                    }
                    built.push(request.desc.build(request.params, renderer)?);
                    if warm_up {
                        renderer.render_with(built.last_mut().expect("pushed above"), ao)?;
                    }
                }
            }
            let technique = built.last_mut().expect("pushed above");
            let started = std::time::Instant::now();
            let frame = renderer.render_with(technique, ao)?;
            let timings = frame.timings.iter().map(|t| (t.label.clone(), t.milliseconds)).collect();
            let images = renderer.read_images(frame)?;
            let render_ms = started.elapsed().as_secs_f64() * 1e3;
            Ok(Rendered { images, timings, params: technique.params.describe(), generation, render_ms })
        })
    }

    /// The debug AOV `name` of the last frame's technique, as (width, height, channels).
    pub fn debug_aov(&mut self, name: &str, generation: u64) -> anyhow::Result<DebugImage> {
        let (Some(live), true) = (self.live.as_mut(), generation == self.generation) else {
            anyhow::bail!("debug AOV '{name}': this frame is no longer its renderer's last (another render, a look or a new seed came after it); render it again and ask at once");
        };
        let (width, height) = (self.width, self.height);
        live.with_dependent_mut(|owner, built| {
            let technique = built.techniques.last_mut().expect("a frame was rendered");
            let mut images = owner.borrow_dependent().debug_aovs(technique, &[name])?;
            let image = images.pop().expect("one image per name");
            let (w, h) = image.size.unwrap_or((width, height));
            Ok((w, h, image.channels))
        })
    }
}

/// A dict of parameters as `KEY=VALUE` assignments, each key with `prefix` before it.
pub fn dict_sets(owner: &str, params: Option<&Bound<'_, PyDict>>, prefix: &str) -> PyResult<Vec<(String, String)>> {
    let mut sets = Vec::new();
    if let Some(params) = params {
        for (key, value) in params.iter() {
            let key: String = key.extract().map_err(|_| PyValueError::new_err(format!("{owner}: parameter names are strings, got {key}")))?;
            sets.push((format!("{prefix}{key}"), param_text(owner, &key, &value)?));
        }
    }
    Ok(sets)
}

/// A parameter's value as the CLI's `KEY=VALUE` text: bools as true/false, numbers as Python
/// writes them, strings as they are.
pub fn param_text(technique: &str, key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = value.cast::<pyo3::types::PyBool>() {
        return Ok(if b.is_true() { "true" } else { "false" }.to_string());
    }
    if value.is_instance_of::<pyo3::types::PyInt>() || value.is_instance_of::<pyo3::types::PyFloat>() || value.is_instance_of::<pyo3::types::PyString>() {
        return Ok(value.str()?.to_string());
    }
    Err(PyValueError::new_err(format!("{technique}: parameter '{key}' must be a str, bool, int or float, got {}", value.get_type().name()?)))
}

/// Renders a scene with any technique; keeps the device, the uploaded scene and the built
/// techniques across calls.
#[pyclass(name = "Renderer", module = "penumbra", frozen, weakref)]
pub struct PyRenderer {
    pub inner: Mutex<Inner>,
}

impl PyRenderer {
    pub fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Inner>> {
        self.inner.try_lock().map_err(|_| PyRuntimeError::new_err("this Renderer is rendering in another thread; give each thread its own Renderer"))
    }
}

pub fn parse_terminator(text: &str) -> PyResult<Terminator> {
    match text {
        "offset" => Ok(Terminator::Offset),
        "raw" => Ok(Terminator::Raw),
        _ => Err(PyValueError::new_err(format!("terminator must be 'offset' or 'raw', got '{text}'"))),
    }
}

fn point(name: &str, value: Option<Vec<f32>>) -> PyResult<Option<glam::Vec3>> {
    match value.as_deref() {
        None => Ok(None),
        Some(&[x, y, z]) => Ok(Some(glam::Vec3::new(x, y, z))),
        Some(other) => Err(PyValueError::new_err(format!("{name}: expected 3 coordinates (x, y, z), got {}", other.len()))),
    }
}

#[pymethods]
impl PyRenderer {
    /// `width`/`height` in pixels (one of them from the camera's aspect when not given);
    /// `camera` the scene camera's index; `terminator` "offset" or "raw"; `exposure` for PNGs;
    /// `ambient` a constant ambient radiance (None: the scene's own, 0 for built-in scenes).
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (scene, width = Some(512), height = None, camera = 0, terminator = "offset", exposure = 1.0, ambient = None))]
    fn new(py: Python<'_>, scene: &Scene, width: Option<u32>, height: Option<u32>, camera: usize, terminator: &str, exposure: f32, ambient: Option<f32>) -> PyResult<PyRenderer> {
        if !(exposure.is_finite() && exposure >= 0.0) {
            return Err(PyValueError::new_err(format!("--exposure must be a finite number ≥ 0, got {exposure}")));
        }
        let mut inner = Inner {
            gpu: None,
            name_or_path: scene.name_or_path.clone(),
            loaded: scene.loaded.clone(),
            prepare: penumbra_study::Prepare { camera, ambient, lights: scene.light_specs(), look: None },
            size: (width, height),
            terminator: parse_terminator(terminator)?,
            exposure,
            prepared: scene.loaded.clone(),
            width: 0,
            height: 0,
            live: None,
            generation: 0,
        };
        crate::worker::run(py, || {
            inner.prepare_scene()?;
            // The device now, so that a machine without one fails here rather than at the first render.
            let gpu = inner.gpu()?;
            gpu.check_image_size(inner.width, inner.height)?;
            Ok(())
        })?;
        Ok(PyRenderer { inner: Mutex::new(inner) })
    }

    /// Moves the camera: from `from_` looking at `at` (world-space points, metres), with a
    /// vertical field of view `fov` in degrees (the CLI's --look-from/--look-at/--fov). With
    /// no arguments the scene's camera again.
    #[pyo3(signature = (from_ = None, at = None, fov = None))]
    fn look(&self, py: Python<'_>, from_: Option<Vec<f32>>, at: Option<Vec<f32>>, fov: Option<f32>) -> PyResult<()> {
        let look = penumbra_study::look_request(point("from_", from_)?, point("at", at)?, fov).py_err()?;
        let mut guard = self.lock()?;
        let inner = &mut *guard;
        let kept = inner.prepare.look;
        inner.prepare.look = look;
        let result = crate::worker::run(py, || inner.prepare_scene());
        if result.is_err() {
            // A failed prepare changed nothing else: the scene, the renderer and its
            // techniques from before the look still stand.
            inner.prepare.look = kept;
        }
        result
    }

    /// Renders one frame with `technique` (see `penumbra.techniques()`) and its `params`
    /// (a dict, the CLI's --set KEY=VALUE); `spp` and `seed` for techniques that sample; `ao`
    /// the ambient-occlusion method (see `penumbra.ao_methods()`, the CLI's --ao) and
    /// `ao_params` its parameters (the CLI's --set ao.KEY=VALUE, keys without `ao.`).
    #[pyo3(signature = (technique = "none", params = None, spp = 1, seed = 0, ao = "none", ao_params = None))]
    #[allow(clippy::too_many_arguments)]
    fn render(slf: &Bound<'_, PyRenderer>, technique: &str, params: Option<&Bound<'_, PyDict>>, spp: u32, seed: u64, ao: &str, ao_params: Option<&Bound<'_, PyDict>>) -> PyResult<Frame> {
        let py = slf.py();
        let this = slf.get();
        let mut guard = this.lock()?;
        let inner = &mut *guard;
        let request = inner.request(technique, params, spp, seed, ao, ao_params)?;
        let name = request.desc.name;
        let rendered = crate::worker::run(py, || inner.render(request, false))?;
        let exposure = inner.exposure;
        drop(guard);
        Frame::new(py, slf, name, rendered, exposure)
    }

    #[getter]
    fn width(&self) -> PyResult<u32> {
        Ok(self.lock()?.width)
    }

    #[getter]
    fn height(&self) -> PyResult<u32> {
        Ok(self.lock()?.height)
    }

    /// The device the frames render on.
    #[getter]
    fn device(&self, py: Python<'_>) -> PyResult<String> {
        let mut guard = self.lock()?;
        let inner = &mut *guard;
        let gpu = crate::worker::run(py, || inner.gpu())?;
        Ok(gpu.describe())
    }

    fn __repr__(&self) -> PyResult<String> {
        let inner = self.lock()?;
        Ok(format!("Renderer({:?}, {}x{}, camera {})", inner.name_or_path, inner.width, inner.height, inner.prepare.camera))
    }
}
