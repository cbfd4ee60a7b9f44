//! penumbra-scene: the scene model, its loaders (glTF 2.0, OBJ, PLY), the glTF exporter,
//! the built-in scenes and the closed-form radiometry that the renderers are tested against.
//! No GPU code lives here.

pub mod builtin;
pub mod gltf_export;
pub mod gltf_load;
pub mod image_file;
pub mod light_spec;
pub mod look;
pub mod model;
pub mod obj_load;
pub mod paths;
pub mod ply_load;
pub mod radiometry;
pub mod shapes;
pub mod subdivide;
pub mod terminator;
pub mod texture;
pub mod validate;

pub use model::*;
pub use texture::{AlphaMode, Filter, Image, Sampler, TextureRef, Wrap};

use std::path::{Path, PathBuf};

/// Everything that can go wrong turning input into a [`Scene`]. Messages name the file and
/// the offending element so a user can fix the input.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read {path}: {error}")]
    Read { path: PathBuf, error: std::io::Error },
    #[error("cannot write {path}: {error}")]
    Write { path: PathBuf, error: std::io::Error },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("invalid scene: {0}")]
    Invalid(String),
    #[error("unknown built-in scene '{name}'; known scenes: {known}")]
    UnknownBuiltin { name: String, known: String },
    #[error("unsupported scene file '{0}': expected .gltf, .glb, .obj or .ply")]
    UnsupportedFormat(PathBuf),
}

pub type Result<T, E = SceneError> = std::result::Result<T, E>;

/// How scene files may be read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Let a file name other files (glTF buffers and images, OBJ material libraries) by an
    /// absolute path or one that climbs out of its own folder; refused by default, so that a
    /// scene from elsewhere cannot make penumbra read `../../etc/hostname`.
    pub allow_outside_paths: bool,
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|error| SceneError::Read { path: path.to_path_buf(), error })
}

/// Loads a scene file by its extension and validates it, with the default [`LoadOptions`].
pub fn load(path: &Path) -> Result<Scene> {
    load_with(path, &LoadOptions::default())
}

/// Loads a scene file by its extension and validates it.
pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Scene> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let scene = match ext.as_deref() {
        Some("gltf") | Some("glb") => gltf_load::load(path, options)?,
        Some("obj") => obj_load::load(path, options)?,
        Some("ply") => ply_load::load(path)?,
        _ => return Err(SceneError::UnsupportedFormat(path.to_path_buf())),
    };
    validate::validate(scene)
}

/// A built-in scene by name, or a file when `name_or_path` is not a built-in name.
pub fn load_named_or_path(name_or_path: &str) -> Result<Scene> {
    load_named_or_path_with(name_or_path, &LoadOptions::default())
}

/// [`load_named_or_path`] with `options` for files.
pub fn load_named_or_path_with(name_or_path: &str, options: &LoadOptions) -> Result<Scene> {
    if let Some(scene) = builtin::by_name(name_or_path) {
        return validate::validate(scene);
    }
    let path = Path::new(name_or_path);
    if path.extension().is_none() && !path.exists() {
        return Err(SceneError::UnknownBuiltin {
            name: name_or_path.to_string(),
            known: builtin::NAMES.iter().chain(builtin::FAMILIES).copied().collect::<Vec<_>>().join(", "),
        });
    }
    load_with(path, options)
}
