//! penumbra-view: `penumbra view`, the interactive viewer.
//!
//! It shows the frame `penumbra render` writes, made by the same [`penumbra::Renderer`] from
//! the same scene, camera and parameters, blitted 1:1 into the window's viewport with the PNG's
//! tone mapping. Around it: an orbit or fly camera, the technique picker (the registry), each
//! technique's parameters as widgets generated from their typed descriptions, the per-pass
//! timings, screenshots with the `penumbra render` command that reproduces them.
//!
//! The renderer and the technique borrow the scene, and a technique is built for one camera
//! (shadow maps are fitted to its frustum, shadow volumes pick z-pass or z-fail from its eye),
//! so a camera move, a resize or a new scene makes a new renderer, and a technique or
//! parameter change a new technique over the same renderer: exactly what the CLI does for one
//! frame. See docs/ARCHITECTURE.md, "The viewer".

mod app;
pub mod camera;
pub mod display;
pub mod lights;
mod reference_error;
mod split;
pub mod timings;
pub mod widgets;
mod window;

use penumbra::FrameSettings;
use penumbra_scene::Scene;
use penumbra_scene::look::Look;
use std::path::{Path, PathBuf};

/// Loads a scene file dropped on the window exactly as the command line loads `--scene`.
pub type SceneLoader = Box<dyn Fn(&Path) -> anyhow::Result<Scene>>;

/// What `penumbra view` was asked for.
pub struct ViewConfig {
    /// The scene, loaded and made renderable by the CLI (its camera `settings.camera` is the
    /// home view).
    pub scene: Scene,
    /// `--scene`'s value, for the printed command.
    pub scene_arg: String,
    pub technique: String,
    pub sets: Vec<(String, String)>,
    /// The ambient-occlusion method (`--ao`) and its parameters (`--set ao.KEY=VALUE`, keys
    /// without the prefix); the panel's picker changes them.
    pub ao: String,
    pub ao_sets: Vec<(String, String)>,
    /// The viewport's size in pixels (the window adds the panel).
    pub viewport: [u32; 2],
    /// Everything but the size, which is the viewport's.
    pub settings: FrameSettings,
    pub exposure: f32,
    /// A camera moved by `--look-from/--look-at/--fov` on the command line.
    pub initial_look: Option<Look>,
    /// The flags `penumbra render` needs besides the scene, technique, parameters, size,
    /// camera and output to render the same frame (`--light`, `--ambient`, `--terminator`, …).
    pub reproduce: Vec<String>,
    /// Render this many frames, write the screenshot if asked, and exit.
    pub frames: Option<u32>,
    pub screenshot: Option<PathBuf>,
    /// The screenshot shows the panels too, at the window's size.
    pub screenshot_ui: bool,
    pub load: SceneLoader,
}

/// Opens the window and runs until it is closed (or `frames` have been rendered). No display
/// or no GPU is an error, never a panic.
pub fn run(config: ViewConfig) -> anyhow::Result<()> {
    app::run(config)
}

/// Quotes a word for a POSIX shell when it needs it, for the printed command.
pub fn shell_word(word: &str) -> String {
    let plain = !word.is_empty() && word.chars().all(|c| c.is_ascii_alphanumeric() || "-_./,=:+@%".contains(c));
    if plain { word.to_string() } else { format!("'{}'", word.replace('\'', r"'\''")) }
}

#[cfg(test)]
mod tests {
    #[test]
    fn shell_words_are_quoted_when_they_need_it() {
        assert_eq!(super::shell_word("plane-sphere"), "plane-sphere");
        assert_eq!(super::shell_word("-1.5,2,3"), "-1.5,2,3");
        assert_eq!(super::shell_word("my scene.glb"), "'my scene.glb'");
        assert_eq!(super::shell_word("it's"), r"'it'\''s'");
    }
}
