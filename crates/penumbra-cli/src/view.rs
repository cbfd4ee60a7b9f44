//! `penumbra view`: the interactive viewer (crate penumbra-view), given the scene the command
//! line loads and the flags that make `penumbra render` reproduce its frames.

use crate::scene_args::{LookRequest, SceneOptions, TerminatorArg, ViewOptions};
use clap::Args;
use penumbra::FrameSettings;
use penumbra::frame::image_size;
use std::path::PathBuf;

#[derive(Args)]
pub struct ViewArgs {
    /// A built-in scene name (see `penumbra scene list`) or a .gltf/.glb/.obj/.ply file.
    #[arg(long, default_value = "columns")]
    pub scene: String,
    #[command(flatten)]
    pub scene_options: SceneOptions,
    /// Technique name (see `penumbra techniques`); the window's picker changes it.
    #[arg(long, default_value = "none")]
    pub technique: String,
    /// A technique parameter, KEY=VALUE, or the --ao method's, ao.KEY=VALUE; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    #[command(flatten)]
    pub ao: crate::scene_args::AoOptions,
    /// The viewport's size in pixels (the window adds the controls panel); default 960 wide,
    /// the height from the camera's aspect.
    #[command(flatten)]
    pub image: crate::image_args::ImageArgs,
    #[command(flatten)]
    pub view: ViewOptions,
    /// Render this many frames, write --screenshot if given, print the frame rate, and exit.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: Option<u32>,
    /// With --frames: the last frame's viewport (alone, at its size) as a PNG, tone-mapped as
    /// `penumbra render` writes it; the `penumbra render` command of the same frame is printed.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// The screenshot shows the whole window, controls included.
    #[arg(long, requires = "screenshot")]
    pub screenshot_ui: bool,
}

/// The viewport's default width: a window that fits a laptop screen beside the panel.
const DEFAULT_WIDTH: u32 = 960;

pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    args.image.check()?;
    if args.screenshot.is_some() && args.frames.is_none() {
        anyhow::bail!("--screenshot needs --frames N (the frame to write); in the window, press P");
    }
    let all_sets = crate::parse_sets(&args.sets)?;
    let ao = args.ao.request(&all_sets)?;
    let (sets, _) = penumbra::ambient_occlusion::split_sets(&all_sets);
    let look = args.view.look()?;
    // The scene as `render` loads it, but with its own camera: the viewer starts from the
    // look and applies every later one to that camera, as `render --look-from` does.
    let unmoved = ViewOptions { look_from: None, look_at: None, fov: None, ..args.view.clone() };
    let scene = crate::scene_args::load_scene(&args.scene, &args.scene_options, &unmoved)?;
    let camera = &scene.cameras[args.view.camera];
    let width = args.image.width.or(if args.image.height.is_none() { Some(DEFAULT_WIDTH) } else { None });
    let (width, height) = image_size(camera, width, args.image.height);
    let initial_look = look.map(|request| match request {
        LookRequest::Look(look) => look,
        // Only the field of view: the camera's own eye and orbit target.
        LookRequest::Fov(fov) => penumbra_scene::look::Look { fov_degrees: Some(fov), ..penumbra_view::camera::home_look(camera, &scene.bounds()) },
    });
    let settings = FrameSettings { width, height, camera: args.view.camera, spp: args.image.spp, seed: args.image.seed, terminator: args.view.terminator.into() };
    let reproduce = reproduce_flags(&args);
    let (options, view) = (args.scene_options.clone(), unmoved);
    let load = Box::new(move |path: &std::path::Path| crate::scene_args::load_scene(&path.display().to_string(), &options, &view));
    penumbra_view::run(penumbra_view::ViewConfig {
        scene,
        scene_arg: args.scene.clone(),
        technique: args.technique.clone(),
        sets,
        ao: ao.desc.name.to_string(),
        ao_sets: ao.sets,
        viewport: [width, height],
        settings,
        exposure: args.image.exposure,
        initial_look,
        reproduce,
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        screenshot_ui: args.screenshot_ui,
        load,
    })
}

/// The flags of this command line that `penumbra render` needs to render the same frame, other
/// than those the viewer writes itself (technique, parameters, size, camera look, exposure,
/// ambient and ambient occlusion).
fn reproduce_flags(args: &ViewArgs) -> Vec<String> {
    let mut flags = Vec::new();
    for light in &args.scene_options.lights {
        flags.extend(["--light".to_string(), light.clone()]);
    }
    if args.scene_options.allow_outside_paths {
        flags.push("--allow-outside-paths".to_string());
    }
    if args.view.camera != 0 {
        flags.extend(["--camera".to_string(), args.view.camera.to_string()]);
    }
    if args.view.terminator == TerminatorArg::Raw {
        flags.extend(["--terminator".to_string(), "raw".to_string()]);
    }
    if args.image.spp != 1 {
        flags.extend(["--spp".to_string(), args.image.spp.to_string()]);
    }
    if args.image.seed != 0 {
        flags.extend(["--seed".to_string(), args.image.seed.to_string()]);
    }
    flags
}
