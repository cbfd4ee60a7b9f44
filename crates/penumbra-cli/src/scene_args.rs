//! The scene flags `render`, `compare` and `bench` share: extra lights and which files a scene
//! file may name, and the loading they drive.

use clap::Args;
pub use penumbra_study::LookRequest;
use penumbra_scene::look;
use penumbra_scene::{LoadOptions, Scene};

#[derive(Args, Clone, Debug, Default)]
pub struct SceneOptions {
    /// A light added to the scene's own (repeatable): point:X,Y,Z:INTENSITY (W/sr),
    /// sun:DX,DY,DZ:IRRADIANCE (W/m², DX,DY,DZ the direction it travels: sun:0,-1,0:3 shines
    /// down) or spot:X,Y,Z:DX,DY,DZ:INTENSITY[:INNER,OUTER] (cone half-angles in degrees,
    /// default 0,45); INTENSITY and IRRADIANCE are one number or R,G,B. A scene with no light
    /// at all gets a default sun from above and behind the camera.
    #[arg(long = "light", value_name = "SPEC", allow_hyphen_values = true)]
    pub lights: Vec<String>,
    /// Let a scene file name files (glTF buffers and images, OBJ material libraries) outside
    /// its own folder or by absolute path; refused otherwise.
    #[arg(long)]
    pub allow_outside_paths: bool,
    /// Render every material opaque (alpha 1, alphaMode OPAQUE; colours and textures kept):
    /// the same geometry without cut-outs or translucent casters, to see what they cost.
    #[arg(long)]
    pub opaque: bool,
}

/// Which camera renders, and the ambient term: `render`, `compare` and `bench` share them.
#[derive(Args, Clone, Debug, Default)]
pub struct ViewOptions {
    /// Index of the scene camera to render from (an automatic framing when the file has none).
    #[arg(long, default_value_t = 0)]
    pub camera: usize,
    /// Constant ambient radiance added as ρ·ambient (overrides the scene's; default none).
    #[arg(long, allow_negative_numbers = true)]
    pub ambient: Option<f32>,
    /// Where shadows are decided on meshes with smooth vertex normals: offset, from the surface
    /// those normals describe (Hanika 2021; no dark notches near the terminator), or raw, from
    /// the flat triangles themselves (the pure geometric truth). Flat meshes are alike in both.
    #[arg(long, value_enum, default_value_t = TerminatorArg::Offset)]
    pub terminator: TerminatorArg,
    /// Moves the camera (--camera's) to look from this world-space point, X,Y,Z in metres;
    /// needs --look-at. Its far plane follows the new eye, so the whole scene stays in view.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub look_from: Option<String>,
    /// The world-space point the moved camera looks at, X,Y,Z in metres; needs --look-from.
    /// Up is +Y (-Z when looking straight up or down).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub look_at: Option<String>,
    /// The camera's full vertical field of view in degrees, in (0, 180) (perspective cameras).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub fov: Option<String>,
}

/// The ambient-occlusion method `render`, `bench` and `view` run (`compare` takes a list).
#[derive(Args, Clone, Debug)]
pub struct AoOptions {
    /// Ambient occlusion: how the frame finds the fraction of the uniform ambient sky
    /// (--ambient) each point sees, AO, which shades the ambient term ρ·ambient·AO. A method
    /// of `penumbra techniques --ao` (none: AO = 1); its parameters are --set ao.KEY=VALUE.
    #[arg(long = "ao", value_name = "METHOD", default_value = "none")]
    pub method: String,
}

impl AoOptions {
    /// The method with the `ao.` assignments of `sets`, checked before any device opens.
    pub fn request(&self, sets: &[(String, String)]) -> anyhow::Result<penumbra_study::AoRequest> {
        penumbra_study::AoRequest::parse(&self.method, sets)
    }
}

/// `--terminator`'s words.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TerminatorArg {
    #[default]
    Offset,
    Raw,
}

impl From<TerminatorArg> for penumbra::frame::Terminator {
    fn from(arg: TerminatorArg) -> Self {
        match arg {
            TerminatorArg::Offset => penumbra::frame::Terminator::Offset,
            TerminatorArg::Raw => penumbra::frame::Terminator::Raw,
        }
    }
}

impl ViewOptions {
    /// `--look-from`, `--look-at` and `--fov` as one request, checked; `None` when none is
    /// given. The numbers are parsed here rather than by clap so that a bad one is an `error:`
    /// line with exit status 1, like every other bad input.
    pub fn look(&self) -> anyhow::Result<Option<LookRequest>> {
        let point = |flag: &str, text: &Option<String>| -> anyhow::Result<Option<glam::Vec3>> {
            text.as_deref().map(|t| look::parse_point(t).map_err(|e| anyhow::anyhow!("{flag}: {e}"))).transpose()
        };
        let ws_eye = point("--look-from", &self.look_from)?;
        let ws_target = point("--look-at", &self.look_at)?;
        let fov_degrees = match self.fov.as_deref() {
            None => None,
            Some(text) => match text.trim().parse::<f32>() {
                Ok(fov) if fov.is_finite() && fov > 0.0 && fov < 180.0 => Some(fov),
                _ => anyhow::bail!("--fov: '{text}' is not a number of degrees in (0, 180)"),
            },
        };
        penumbra_study::look_request(ws_eye, ws_target, fov_degrees)
    }
}

impl SceneOptions {
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions { allow_outside_paths: self.allow_outside_paths }
    }
}

/// Loads a built-in scene by name or a file and makes it renderable from camera `--camera`
/// ([`penumbra_study::prepare`], as the Python `Renderer` does): an automatic framing when it
/// has no camera, `--ambient`, the `--light`s after its own, a default sun when it then has
/// none, and the camera moved by `--look-from`/`--look-at`/`--fov`.
pub fn load_scene(name_or_path: &str, options: &SceneOptions, view: &ViewOptions) -> anyhow::Result<Scene> {
    let request = penumbra_study::Prepare { camera: view.camera, ambient: view.ambient, lights: options.lights.clone(), look: view.look()? };
    let scene = penumbra_study::load(name_or_path, &options.load_options(), options.opaque)?;
    penumbra_study::prepare(scene, name_or_path, &request)
}
