//! `penumbra.Scene`: a built-in scene or a loaded file, with the lights a user adds.

use crate::errors::IntoPy;
use pyo3::prelude::*;
use std::sync::Arc;

/// A scene as loaded, with the `--light` specs added to it; a [`crate::renderer::Renderer`]
/// makes it renderable (camera, default sun, look) exactly as the CLI does.
#[pyclass(module = "penumbra", frozen)]
pub struct Scene {
    /// The built-in name or the path, as messages name it.
    pub name_or_path: String,
    pub loaded: Arc<penumbra_scene::Scene>,
    /// How it was loaded, so that a pickled scene (a Ray task's argument) loads again alike.
    origin: Origin,
    /// Lights added with [`Scene::add_light`], in the CLI's `--light` grammar.
    pub lights: std::sync::Mutex<Vec<String>>,
}

/// What a pickled scene holds: (name or path, built-in?, allow_outside_paths, opaque, lights).
type SceneState = (String, bool, bool, bool, Vec<String>);

/// Where a scene came from: (built-in?, allow_outside_paths, opaque).
#[derive(Clone, Copy)]
struct Origin {
    builtin: bool,
    allow_outside_paths: bool,
    opaque: bool,
}

impl Scene {
    fn new(name_or_path: String, loaded: penumbra_scene::Scene, origin: Origin) -> Scene {
        Scene { name_or_path, loaded: Arc::new(loaded), origin, lights: std::sync::Mutex::new(Vec::new()) }
    }

    /// A built-in name or a scene file, with the lights given.
    pub fn open(py: Python<'_>, name_or_path: &str, lights: &[String]) -> PyResult<Scene> {
        let (builtin, loaded) = crate::worker::run(py, || match builtin_scene(name_or_path)? {
            Some(scene) => Ok((true, scene)),
            None => Ok((false, penumbra_scene::load_named_or_path_with(name_or_path, &Default::default())?)),
        })?;
        let scene = Scene::new(name_or_path.to_string(), loaded, Origin { builtin, allow_outside_paths: false, opaque: false });
        for spec in lights {
            scene.add_light(spec.clone())?;
        }
        Ok(scene)
    }

    pub fn light_specs(&self) -> Vec<String> {
        self.lights.lock().expect("no panics while held").clone()
    }

    /// The scene with the added lights, for `info` and `export`.
    fn with_lights(&self) -> PyResult<penumbra_scene::Scene> {
        let mut scene = (*self.loaded).clone();
        penumbra_study::setup::push_lights(&mut scene, &self.light_specs()).py_err()?;
        Ok(scene)
    }
}

/// The built-in scene `name`, validated as the CLI loads it; `None` for another name.
fn builtin_scene(name: &str) -> anyhow::Result<Option<penumbra_scene::Scene>> {
    Ok(penumbra_scene::builtin::by_name(name).map(penumbra_scene::validate::validate).transpose()?)
}

#[pymethods]
impl Scene {
    /// A built-in scene (`penumbra scene list`: plane-sphere, columns, …, sphere-box-N,
    /// foliage-N); `opaque=True` renders every material opaque (`--opaque`).
    #[staticmethod]
    #[pyo3(signature = (name, opaque = false))]
    fn builtin(py: Python<'_>, name: String, opaque: bool) -> PyResult<Scene> {
        let scene = crate::worker::run(py, || {
            let Some(mut scene) = builtin_scene(&name)? else {
                let known = penumbra_scene::builtin::NAMES.iter().chain(penumbra_scene::builtin::FAMILIES).copied().collect::<Vec<_>>();
                return Err(penumbra_scene::SceneError::UnknownBuiltin { name: name.clone(), known: known.join(", ") }.into());
            };
            if opaque {
                scene.make_opaque();
            }
            Ok(scene)
        })?;
        Ok(Scene::new(name, scene, Origin { builtin: true, allow_outside_paths: false, opaque }))
    }

    /// A .gltf, .glb, .obj or .ply file. Files it names outside its own folder are refused
    /// unless `allow_outside_paths=True` (`--allow-outside-paths`).
    #[staticmethod]
    #[pyo3(signature = (path, allow_outside_paths = false, opaque = false))]
    fn load(py: Python<'_>, path: std::path::PathBuf, allow_outside_paths: bool, opaque: bool) -> PyResult<Scene> {
        let options = penumbra_scene::LoadOptions { allow_outside_paths };
        let scene = crate::worker::run(py, || {
            let mut scene = penumbra_scene::load_with(&path, &options)?;
            if opaque {
                scene.make_opaque();
            }
            Ok(scene)
        })?;
        Ok(Scene::new(path.display().to_string(), scene, Origin { builtin: false, allow_outside_paths, opaque }))
    }

    /// Adds a light in the CLI's `--light` grammar: point:X,Y,Z:INTENSITY,
    /// sun:DX,DY,DZ:IRRADIANCE or spot:X,Y,Z:DX,DY,DZ:INTENSITY[:INNER,OUTER].
    fn add_light(&self, spec: String) -> PyResult<()> {
        penumbra_study::setup::parse_light(&spec).py_err()?;
        self.lights.lock().expect("no panics while held").push(spec);
        Ok(())
    }

    /// `penumbra scene info --json` of this scene, its added lights included, as a dict.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::json_to_py(py, &penumbra_study::catalog::scene_info_json(&self.with_lights()?))
    }

    /// Writes the scene, its added lights included, as glTF 2.0 binary (.glb).
    fn export(&self, path: std::path::PathBuf) -> PyResult<()> {
        if path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("glb") {
            return Err(pyo3::exceptions::PyValueError::new_err(format!("{}: export writes glTF binary, use a .glb file name", path.display())));
        }
        penumbra_scene::gltf_export::write_glb(&self.with_lights()?, &path).py_err()
    }

    /// Pickled as how it was loaded (a file is read again where it is unpickled).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, SceneState)> {
        let this = slf.get();
        let restore = slf.py().import("penumbra._native")?.getattr("_restore_scene")?;
        let o = this.origin;
        // A file by its absolute path: a Ray worker may run in another folder.
        let source = if o.builtin { this.name_or_path.clone() } else { std::path::absolute(&this.name_or_path)?.display().to_string() };
        Ok((restore, (source, o.builtin, o.allow_outside_paths, o.opaque, this.light_specs())))
    }

    /// A built-in name or a scene file (what a sweep grid's `scenes` list holds).
    #[staticmethod]
    fn _open(py: Python<'_>, name_or_path: String) -> PyResult<Scene> {
        Scene::open(py, &name_or_path, &[])
    }

    #[getter(name_or_path)]
    fn get_name_or_path(&self) -> String {
        self.name_or_path.clone()
    }


    #[getter]
    fn name(&self) -> String {
        self.loaded.name.clone()
    }

    fn __repr__(&self) -> String {
        let added = self.light_specs().len();
        let added = if added > 0 { format!(", {added} added light(s)") } else { String::new() };
        format!("Scene({:?}: {} triangles, {} light(s){added})", self.name_or_path, self.loaded.triangle_count(), self.loaded.lights.len())
    }
}

/// Unpickles a [`Scene`]: loads it again as it was loaded (`Scene.__reduce__`).
#[pyfunction]
pub fn _restore_scene(py: Python<'_>, name_or_path: String, builtin: bool, allow_outside_paths: bool, opaque: bool, lights: Vec<String>) -> PyResult<Scene> {
    let scene = if builtin { Scene::builtin(py, name_or_path, opaque)? } else { Scene::load(py, name_or_path.into(), allow_outside_paths, opaque)? };
    for spec in lights {
        scene.add_light(spec)?;
    }
    Ok(scene)
}
