//! penumbra for Python: the engine in-process (module `penumbra`, its native part
//! `penumbra._native`). A [`scene::Scene`] is loaded once, a [`renderer::PyRenderer`] keeps
//! the device, the uploaded scene and the built techniques, and each render returns a
//! [`frame::Frame`] of numpy arrays: the same bits `penumbra render` writes, because both go
//! through penumbra-study's scene setup and penumbra's `Renderer`.
//!
//! Every call that touches the device or the CPU tracer runs without the GIL and honours
//! Ctrl-C (worker.rs); errors carry the CLI's text (errors.rs).

mod compare;
mod errors;
mod frame;
mod renderer;
mod scene;
mod sweep;
mod worker;

use pyo3::prelude::*;

/// `value` as Python objects (dicts, lists, numbers, strings), through Python's json module.
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (value.to_string(),))
}

/// Every technique with its parameters: `penumbra techniques --json`, each row a dict with
/// `name`.
#[pyfunction]
fn techniques(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    json_to_py(py, &penumbra_study::catalog::techniques_json())
}

/// Every ambient-occlusion method with its parameters: `penumbra techniques --ao --json`
/// (parameter keys as `Renderer.render(ao_params=...)` takes them, without `ao.`).
#[pyfunction]
fn ao_methods(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    json_to_py(py, &penumbra_study::catalog::ao_methods_json())
}

/// The built-in scene names (`penumbra scene list`), without the families (sphere-box-N, …).
#[pyfunction]
fn builtin_scenes() -> Vec<&'static str> {
    penumbra_scene::builtin::NAMES.to_vec()
}

/// Every channel of a single-layer float EXR (what `penumbra render --out x.exr --aov ...`
/// writes) as a dict of H × W float32 arrays, by channel name (R, G, B; Z; light0, ...).
#[pyfunction]
fn read_exr<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    use errors::IntoPy;
    let (width, height, channels) = py.detach(|| penumbra::frame::images::read_exr(&path)).py_err()?;
    let dict = pyo3::types::PyDict::new(py);
    for (name, samples) in channels {
        dict.set_item(name, frame::array(py, samples, height, width, None)?)?;
    }
    Ok(dict)
}

/// Removes the private runtime folder at interpreter exit (registered with `atexit`).
#[pyfunction]
fn _remove_runtime_dir() {
    penumbra_gpu::remove_made_runtime_dir();
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Rust's warnings (a scene without lights gets a default sun, ...) as Python logging
    // records, which Python prints as the CLI prints its warn: lines.
    pyo3_log::init();
    // Mesa prints its own "error:" lines when XDG_RUNTIME_DIR is unusable, as on the CLI.
    // SAFETY: setting an environment variable races only with another thread reading the
    // environment at the same moment; this runs once, at import, holding the GIL, before
    // penumbra starts any thread. The folder is removed at exit (atexit below), not by the guard.
    std::mem::forget(unsafe { penumbra_gpu::ensure_runtime_dir() });
    m.add_function(wrap_pyfunction!(_remove_runtime_dir, m)?)?;
    m.py().import("atexit")?.call_method1("register", (m.getattr("_remove_runtime_dir")?,))?;
    m.add_function(wrap_pyfunction!(techniques, m)?)?;
    m.add_function(wrap_pyfunction!(ao_methods, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_scenes, m)?)?;
    m.add_function(wrap_pyfunction!(read_exr, m)?)?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<renderer::PyRenderer>()?;
    m.add_class::<frame::Frame>()?;
    m.add_class::<sweep::Reference>()?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_reference, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_cells, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_restore_reference, m)?)?;
    m.add_function(wrap_pyfunction!(scene::_restore_scene, m)?)?;
    Ok(())
}
